#include <mtk/fk.hpp>

#include "assimp_check.hpp"
#include "test_support.hpp"

namespace mtk {
namespace {

using test::error_of;
using test::import_path;
using test::import_text;

const std::string header = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -10 0
    }
  }
}
MOTION
)";
// Line numbers below: "Frames:" is line 17, the first row line 19.
const std::string two_frames = header + "Frames: 2\nFrame Time: 0.033333\n0 20 0 0 0 0 10 0 0\n1 20 0 0 0 90 0 45 0\n";

std::string what(const std::string& text, const std::string& name = "walk.bvh") {
  return error_of([&] { import_text(text, name); }).what();
}

TEST(BvhImport, ReadsHierarchyChannelsAndMotion) {
  Clip clip = import_text(two_frames, "walk.bvh");
  ASSERT_EQ(clip.skeleton.size(), 2);
  EXPECT_EQ(clip.skeleton[1].name, "Leg");
  EXPECT_EQ(clip.skeleton[1].parent, 0);
  EXPECT_EQ(clip.skeleton[0].channels.size(), 6u);
  ASSERT_TRUE(clip.skeleton[1].end_site);
  EXPECT_EQ(clip.motion.frame_count(), 2);
  EXPECT_DOUBLE_EQ(clip.motion.frame_rate, 30.0);  // 0.033333 snaps to 30
  auto p = world_positions(clip);
  // Frame 1: hips at (1, 20, 0) turned 90 degrees about Y, leg turned 45 about X.
  EXPECT_LT((p[2] - Vec3(1, 20, 0)).norm(), 1e-12);
  EXPECT_LT((p[3] - Vec3(1, 10, 0)).norm(), 1e-12);
  auto tips = world_end_sites(clip.skeleton, clip.motion, 1, 2);
  Vec3 leg_down = Vec3(0, -10, 0);
  Vec3 expected = Vec3(1, 10, 0) + (axis_rotation(Axis::y, std::numbers::pi / 2) * axis_rotation(Axis::x, std::numbers::pi / 4)) * leg_down;
  EXPECT_LT((tips[0] - expected).norm(), 1e-12);
}

TEST(BvhImport, TolerantOfLayoutVariants) {
  // CRLF and mixed endings, tabs, a brace on the joint line, a colon name, lower-case channel
  // names, a frame time without leading zero, a channel subset, blank lines in the motion.
  std::string text =
      "HIERARCHY\r\nROOT\tmixamorig:Hips {\r\n\tOFFSET\t0  0\t0\n\tCHANNELS 4 Yposition xrotation Zrotation Yrotation\r\n"
      "\tJOINT mixamorig:Spine\n\t{\r\n\t\tOFFSET 0 5 0\n\t\tCHANNELS 2 Xrotation Zrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 "
      "0\n\t\t}\n"
      "\t}\r\n}\r\nMOTION\r\nFrames:\t2\r\nFrame Time: .0083333\r\n10 0 0 0 5 5\r\n\r\n11\t1 2 3   4 5\n";
  Clip clip = import_text(text, "mixamo.bvh");
  EXPECT_EQ(clip.skeleton[0].name, "mixamorig:Hips");
  EXPECT_EQ(clip.skeleton[1].name, "mixamorig:Spine");
  EXPECT_DOUBLE_EQ(clip.motion.frame_rate, 120.0);
  EXPECT_EQ(clip.motion.frame_count(), 2);
  // Only Y is animated; X and Z keep the offset.
  EXPECT_TRUE(clip.motion.translation(1, 0).isApprox(Vec3(0, 11, 0)));
}

TEST(BvhImport, MoreRowsThanDeclaredReadsTheDeclaredAndWarns) {
  std::vector<std::string> warnings;
  Clip clip = import_text(header + "Frames: 1\nFrame Time: 0.01\n0 0 0 0 0 0 0 0 0\n1 1 1 1 1 1 1 1 1\n", "extra.bvh", {}, &warnings);
  EXPECT_EQ(clip.motion.frame_count(), 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "extra.bvh:20: 1 more motion line than 'Frames: 1' declares; read 1 frames");
}

TEST(BvhImport, UnitIsGuessedOrGiven) {
  Clip guessed = import_text(two_frames, "walk.bvh");
  EXPECT_TRUE(guessed.metadata.unit_guessed);
  Clip given = import_text(two_frames, "walk.bvh", {{"unit", "cm"}});
  EXPECT_FALSE(given.metadata.unit_guessed);
  EXPECT_DOUBLE_EQ(given.metadata.metres_per_unit, 0.01);
}

// Every malformed input fails with the file, the line and what was wrong.
struct BadInput {
  const char* name;
  std::string text;
  std::string message;
};

std::string replace(std::string s, const std::string& from, const std::string& to) {
  auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

std::string nested(int depth) {
  std::string s = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int d = 0; d < depth; ++d) s += "JOINT j" + std::to_string(d) + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n";
  return s;
}

TEST(BvhBadInput, EachFailsWithAClearLocatedMessage) {
  const std::vector<BadInput> cases = {
      {"empty", "", "walk.bvh:1:1: empty file (expected HIERARCHY) [bvh]"},
      {"blank", " \n\n  \n", "walk.bvh:4:1: empty file (expected HIERARCHY) [bvh]"},
      {"random bytes",
       std::string("\x7f"
                   "ELF\x02\x01\x01\0\0\0",
                   10),
       "walk.bvh:1:1: expected HIERARCHY, found '\\x7fELF\\x02\\x01\\x01\\x00"},  // control bytes escaped
      {"cut in hierarchy", two_frames.substr(0, two_frames.find("End Site")),
       "walk.bvh:10:5: file ends inside joint 'Leg' (missing '}') [bvh]"},
      {"cut in motion", two_frames.substr(0, two_frames.rfind("1 20")),
       "walk.bvh:20:1: file ends after 1 of the 2 frames declared on line 17 [bvh]"},
      {"cut mid row", two_frames.substr(0, two_frames.rfind(" 45 0")),
       "walk.bvh:20:16: motion row of frame 1 has 7 values, expected 9 [bvh]"},
      {"bad number", replace(two_frames, "OFFSET 0 -10 0", "OFFSET 0 -1.0.0 0"),
       "walk.bvh:8:14: expected OFFSET value (a number), found '-1.0.0' [bvh]"},
      {"word for number", replace(two_frames, "OFFSET 0 -10 0", "OFFSET 0 down 0"),
       "walk.bvh:8:14: expected OFFSET value (a number), found 'down' [bvh]"},
      {"missing brace", replace(two_frames, "JOINT Leg\n  {\n", "JOINT Leg\n"), "walk.bvh:7:5: expected '{', found 'OFFSET' [bvh]"},
      {"missing closing brace", replace(two_frames, "  }\n}\nMOTION", "  }\nMOTION"),
       "walk.bvh:15:1: expected JOINT, End Site or '}', found 'MOTION' [bvh]"},
      {"unknown channel", replace(two_frames, "CHANNELS 3 Zrotation", "CHANNELS 3 Wrotation"),
       "walk.bvh:9:16: unknown channel 'Wrotation' [bvh]"},
      {"duplicate channel", replace(two_frames, "CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrotation Zrotation"),
       "walk.bvh:9:26: channel 'Zrotation' listed twice [bvh]"},
      {"huge channel count", replace(two_frames, "CHANNELS 3", "CHANNELS 100000000"),
       "walk.bvh:9:14: channel count must be 0 to 6, found 100000000 [bvh]"},
      {"channels short", replace(two_frames, "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation"),
       "walk.bvh:9:25: CHANNELS declares 3 channels but lists 1 [bvh]"},
      {"negative frames", replace(two_frames, "Frames: 2", "Frames: -2"),
       "walk.bvh:17:9: frame count must not be negative, found -2 [bvh]"},
      {"huge frames", replace(two_frames, "Frames: 2", "Frames: 100000000000"),
       "walk.bvh:17: Frames: 100000000000 cannot fit in the 41 bytes left in the file (9 channels per frame) [bvh]"},
      {"overflowing frames", replace(two_frames, "Frames: 2", "Frames: 99999999999999999999999"),
       "walk.bvh:17:9: frame count is out of range: '99999999999999999999999' [bvh]"},
      {"non-numeric frames", replace(two_frames, "Frames: 2", "Frames: many"),
       "walk.bvh:17:9: expected frame count (an integer), found 'many' [bvh]"},
      {"zero frame time", replace(two_frames, "Frame Time: 0.033333", "Frame Time: 0"),
       "walk.bvh:18:13: frame time must be positive, found 0.000000 [bvh]"},
      {"short row", replace(two_frames, "1 20 0 0 0 90 0 45 0", "1 20 0 0 0 90 0 45"),
       "walk.bvh:20:19: motion row of frame 1 has 8 values, expected 9 [bvh]"},
      {"long row", replace(two_frames, "1 20 0 0 0 90 0 45 0", "1 20 0 0 0 90 0 45 0 7"),
       "walk.bvh:20:22: motion row of frame 1 has more than the expected 9 values [bvh]"},
      {"nan value", replace(two_frames, "0 45 0", "0 nan 0"), "walk.bvh:20:17: channel value is not a finite number: 'nan' [bvh]"},
      {"infinite value", replace(two_frames, "0 45 0", "0 1e400 0"), "walk.bvh:20:17: channel value is out of range: '1e400' [bvh]"},
      {"deep nesting", nested(300), "walk.bvh:1026:1: hierarchy nested deeper than 256 levels [bvh]"},
      {"no root", "HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 1\n", "walk.bvh:2:1: HIERARCHY has no ROOT joint [bvh]"},
      {"duplicate joint", replace(two_frames, "JOINT Leg", "JOINT Hips"), "walk.bvh:6:9: joint name 'Hips' used twice [bvh]"},
      {"offset after joint", replace(two_frames, "    End Site", "    OFFSET 1 2 3\n    End Site"),
       "walk.bvh:10:5: OFFSET must come right after the joint's '{' [bvh]"},
      {"no motion section", two_frames.substr(0, two_frames.find("MOTION")),
       "walk.bvh:16:1: file ends inside the HIERARCHY section (expected ROOT or MOTION) [bvh]"},
  };
  for (const auto& c : cases) {
    std::string message = what(c.text);
    EXPECT_EQ(message.substr(0, c.message.size()), c.message) << c.name;
  }
}

TEST(BvhExport, RoundTripKeepsLayoutAndPositions) {
  Clip clip = import_text(two_frames, "walk.bvh");
  std::string text = test::export_text(clip, "bvh");
  EXPECT_NE(text.find("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"), std::string::npos);
  EXPECT_NE(text.find("Frame Time: 0.03333333333"), std::string::npos);
  Clip back = import_text(text, "back.bvh");
  EXPECT_LT(world_position_error(clip, back).max, 1e-9);
}

TEST(BvhExport, RotationOrderOptionRewritesChannels) {
  Clip clip = import_path(test::sample("09_06.bvh"));
  std::string text = test::export_text(clip, "bvh", {{"rotation-order", "XYZ"}, {"precision", "9"}});
  EXPECT_EQ(text.find("Zrotation Xrotation Yrotation"), std::string::npos);
  EXPECT_NE(text.find("CHANNELS 3 Xrotation Yrotation Zrotation"), std::string::npos);
  Clip back = import_text(text, "back.bvh");
  EXPECT_LT(world_position_error(clip, back).max, 1e-6 * rest_height(clip.skeleton, UpAxis::y));
}

TEST(BvhExport, ChannelSubsetThatCannotHoldTheMotionIsWidened) {
  Clip clip = import_text(two_frames, "walk.bvh");
  clip.skeleton[1].channels = {Channel::rx};  // but the leg also turns about Z and Y
  std::vector<std::string> warnings;
  std::string text = test::export_text(clip, "bvh", {}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("'Leg'"), std::string::npos);
  Clip back = import_text(text, "back.bvh");
  EXPECT_LT(world_position_error(clip, back).max, 1e-5);
}

TEST(BvhExport, BadOptionsAreUsageErrors) {
  Clip clip = import_text(two_frames, "walk.bvh");
  EXPECT_EQ(error_of([&] { test::export_text(clip, "bvh", {{"precision", "40"}}); }).code(), ErrorCode::usage);
  EXPECT_EQ(error_of([&] { test::export_text(clip, "bvh", {{"rotation-order", "XXY"}}); }).code(), ErrorCode::usage);
}

TEST(BvhExport, AssimpReadsWhatMtkWritesWithTheSamePositions) {
  Clip clip = import_path(test::sample("09_06.bvh"));
  auto out = test::temp_dir() / "09_06.bvh";
  CollectedDiagnostics d;
  test::registry().export_file(clip, out, "", {}, d);
  test::AssimpComparison c = test::compare_with_assimp(out, clip);
  ASSERT_TRUE(c.read) << c.error;
  EXPECT_EQ(c.frames, clip.motion.frame_count());
  EXPECT_EQ(c.joints_compared, clip.skeleton.size());
  EXPECT_LT(c.max_error, 1e-4 * rest_height(clip.skeleton, UpAxis::y)) << c.worst;
}

}  // namespace
}  // namespace mtk
