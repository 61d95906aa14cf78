// Joint names come from strangers' files (a glTF or FBX name may hold a newline, a quote,
// a NUL, an escape sequence): every exporter writes them so that its file reads back, the
// same skeleton in the same place, and no name carries a control character into a file
// that the format reads as structure (BVH's lines, FBX's "Name\0\1Class").
#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <set>

namespace mtk {
namespace {

namespace fs = std::filesystem;

Clip hostile_named_clip() {
  Clip clip = test::import_path(test::sample("09_06.bvh"));
  const std::vector<std::string> names = {
      "a\nMOTION\nFrames: 1\nFrame Time: 1",
      "a\rMOTION",  // the same as the one above once sanitised: names stay unique
      "tab\tname",
      "quote\"name",
      "comma,name",
      "esc\x1b[31mred",
      "bel\x07",
      "brace{",
      "}",
      " spaced ",
      "\xc3\xbc"
      "n"
      "\xc3\xaf"
      "c"
      "\xc3\xb6"
      "d"
      "\xc3\xa9",  // UTF-8
      "f\xfcr",    // Latin-1, as HDM05's headers
      std::string("nul\0x", 5),
      std::string("sep\0\1Model", 10),
      std::string(2000, 'L'),
      "End Site",
  };
  for (std::size_t k = 0; k < names.size(); ++k) clip.skeleton.joints[k + 1].name = names[k];
  validate(clip, "the hostile clip");
  return clip;
}

bool has_control(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 || c == 0x7f) return true;
  return false;
}

TEST(Names, EveryReadableExportReadsBackWithTheSameSkeletonAndClean) {
  const Clip clip = hostile_named_clip();
  const std::vector<Vec3> expected = world_positions(clip);
  const fs::path dir = test::temp_dir();
  const std::vector<std::pair<std::string, OptionValues>> outputs = {
      {"x.bvh", {}}, {"x.exr", {}}, {"x.gltf", {}}, {"x.glb", {}}, {"x.fbx", {}}, {"ascii.fbx", {{"format", "ascii"}}},
  };
  for (const auto& [name, options] : outputs) {
    SCOPED_TRACE(name);
    const fs::path path = test::export_path(clip, dir / name, options);
    Clip back;
    ASSERT_NO_THROW(back = test::import_path(path)) << name;
    ASSERT_EQ(back.skeleton.size(), clip.skeleton.size());
    std::set<std::string> seen;
    for (std::size_t j = 0; j < back.skeleton.joints.size(); ++j) {
      const std::string& got = back.skeleton.joints[j].name;
      EXPECT_TRUE(seen.insert(got).second) << "unique: " << printable(got);
      if (name == "x.exr") {
        EXPECT_EQ(got, clip.skeleton.joints[j].name) << "EXR keeps names as bytes";
      } else {
        EXPECT_FALSE(has_control(got)) << printable(got);
        if (name != "x.bvh") EXPECT_EQ(valid_utf8(got), got) << "glTF and FBX are UTF-8: " << printable(got);
      }
    }
    // Same place: world positions of every joint (units as each format keeps them).
    const std::vector<Vec3> got = world_positions(back);
    ASSERT_EQ(got.size(), expected.size());
    const double scale = back.metadata.metres_per_unit / clip.metadata.metres_per_unit;
    double worst = 0;
    for (std::size_t k = 0; k < got.size(); ++k) worst = std::max(worst, (got[k] * scale - expected[k]).norm());
    EXPECT_LT(worst, 1e-3) << "largest joint distance, in the source's unit";
  }
  // The text formats' names as written: BVH's are whole lines.
  const std::string bvh = test::read_file(dir / "x.bvh");
  EXPECT_EQ(bvh.find("\nMOTION\n"), bvh.rfind("\nMOTION\n")) << "a name injected lines";
  EXPECT_NE(bvh.find("JOINT a_MOTION_Frames: 1_Frame Time: 1\n"), std::string::npos);
  EXPECT_NE(bvh.find("JOINT \xc3\xbc"
                     "n"
                     "\xc3\xaf"
                     "c"
                     "\xc3\xb6"
                     "d"
                     "\xc3\xa9\n"),
            std::string::npos)
      << "UTF-8 stays";
}

TEST(Names, ExportersSayWhichNamesTheyChanged) {
  std::vector<std::string> warnings;
  test::export_text(hostile_named_clip(), "bvh", {}, &warnings);
  bool said = false;
  for (const auto& w : warnings) said = said || w.find("joint names") != std::string::npos;
  EXPECT_TRUE(said) << "a warning names the changed joints";
  // A clean skeleton writes without a word.
  warnings.clear();
  test::export_text(test::import_path(test::sample("09_06.bvh")), "bvh", {}, &warnings);
  EXPECT_TRUE(warnings.empty());
}

TEST(Names, AChainDeeperThanAnyFormatHoldsIsRefusedNotACrash) {
  // 100,000 joints each the child of the last (Clip.from_arrays allows it) crashed the
  // BVH writer's recursion.
  Clip clip;
  for (int j = 0; j < 100000; ++j) clip.skeleton.joints.push_back(Joint{"j" + std::to_string(j), j - 1, Vec3(0, 1, 0)});
  clip.skeleton.joints[0].channels = {Channel::rz, Channel::rx, Channel::ry};
  clip.motion = Motion(1, 100000, 30, {});
  Error e = test::error_of([&] { validate(clip, "chain"); });
  EXPECT_NE(e.message().find("nest deeper than"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace mtk
