#include <mtk/fk.hpp>
#include <mtk/units.hpp>

#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mtk {
namespace {

using test::error_of;
using test::temp_dir;
using test::write_file;
namespace fs = std::filesystem;

const std::string asf_text = R"(# comment with a Latin-1 byte: f)"
                             "\xfc"
                             R"(r Bonn
:version 1.10
:name test
:units
  mass 1.0
  length 1.0
  angle deg
:documentation
   free text
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 1 0 0
     length 2
     axis 0 0 90 XYZ
    dof rx
    limits (-180.0 180.0)
  end
  begin
     id 2
     name lower
     direction 0 -1 0
     length 3
     axis 0 0 0 XYZ
    dof rx ry rz
    limits (-inf inf)
           (-180 180)
           ( -180 180 )
  end
:hierarchy
  begin
    root upper
    upper lower
  end
)";

const std::string amc_text = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nupper 90\nlower 0 0 0\n2\nlower 0 0 0\nupper 0\n";

// Writes a skeleton and motion into a fresh folder; returns the AMC path.
fs::path write_pair(const std::string& asf, const std::string& amc, const std::string& asf_name = "12.asf",
                    const std::string& amc_name = "12_01.amc") {
  fs::path dir = temp_dir();
  write_file(dir / asf_name, asf);
  write_file(dir / amc_name, amc);
  return dir / amc_name;
}

std::string what(const std::string& asf, const std::string& amc) {
  fs::path amc_path = write_pair(asf, amc);
  std::string message = error_of([&] { test::import_path(amc_path); }).what();
  // Messages name the file by path; keep only its name for comparison.
  std::string dir = amc_path.parent_path().string() + "/";
  for (std::size_t at; (at = message.find(dir)) != std::string::npos;) message.erase(at, dir.size());
  return message;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(AsfAmc, BoneTransformIsAxisFrameConjugatedDofRotation) {
  Clip clip = test::import_path(write_pair(asf_text, amc_text));
  ASSERT_EQ(clip.skeleton.size(), 3);
  EXPECT_EQ(clip.motion.frame_count(), 2);
  EXPECT_DOUBLE_EQ(clip.motion.frame_rate, 120.0);
  auto p = world_positions(clip);
  // upper: rx 90 about an axis frame turned 90 about z, i.e. 90 about world y.
  EXPECT_LT((p[2] - Vec3(0, 0, -2)).norm(), 1e-12);  // lower starts where upper ends
  auto tips = world_end_sites(clip.skeleton, clip.motion, 0, 2);
  EXPECT_LT((tips[0] - Vec3(0, -3, -2)).norm(), 1e-12);
  // Frame 2 lists bones in another order and leaves the root out: rest pose.
  EXPECT_LT((p[5] - Vec3(2, 0, 0)).norm(), 1e-12);
  EXPECT_LT((tips[1] - Vec3(2, -3, 0)).norm(), 1e-12);
}

TEST(AsfAmc, RadiansAndTranslationAndLengthDofs) {
  std::string asf = replace(asf_text, "    dof rx ry rz", "    dof tx rz l");
  asf = replace(asf, "    limits (-inf inf)\n           (-180 180)\n           ( -180 180 )\n", "");
  std::string amc = ":RADIANS\n1\nroot 1 2 3 0 0 0\nupper 0\nlower 0.5 " + std::to_string(std::numbers::pi / 2) + " 0\n";
  Clip clip = test::import_path(write_pair(asf, amc));
  auto p = world_positions(clip);
  EXPECT_LT((p[0] - Vec3(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT((p[2] - Vec3(3.5, 2, 3)).norm(), 1e-12);  // lower moved 0.5 along its x axis
}

TEST(AsfAmc, CmuSampleMatchesItsAmcValuesExactly) {
  Clip clip = test::import_path(test::sample("01_01.amc"));
  EXPECT_EQ(clip.skeleton.size(), 31);
  EXPECT_EQ(clip.motion.frame_count(), 2751);
  EXPECT_NEAR(clip.metadata.metres_per_unit, 0.056444, 1e-6);
  // Frame 1 of the file: "lfemur 4.00236 1.20472 -13.8412".
  int lfemur = clip.skeleton.find("lfemur");
  double values[3];
  EXPECT_LT(channel_values(clip.skeleton[lfemur], clip.motion.rotation(0, lfemur), values), 1e-12);
  EXPECT_NEAR(radians_to_degrees(values[0]), 4.00236, 1e-9);
  EXPECT_NEAR(radians_to_degrees(values[1]), 1.20472, 1e-9);
  EXPECT_NEAR(radians_to_degrees(values[2]), -13.8412, 1e-9);
  // The ASF lists lfemur's children and ends: joints are placed at bone starts.
  EXPECT_LT((clip.skeleton[clip.skeleton.find("ltibia")].offset - Vec3(0.34202, -0.939693, 0) * 7.1578).norm(), 1e-12);
}

// CMU's own BVH conversion of 01_01 (frame 0 there is an added T-pose) places legs and spine
// where mtk does, and every bone it kept at ASF length points the same way.
TEST(AsfAmc, AgreesWithCmusBvhConversion) {
  auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not present";
  Clip amc = test::import_path(test::sample("01_01.amc"));
  Clip bvh = test::import_path(*data / "cmu-bvh/cgspeed-motionbuilder/01/01_01.bvh");
  ASSERT_EQ(bvh.motion.frame_count(), amc.motion.frame_count() + 1);
  const std::vector<std::pair<std::string, std::string>> same_place = {
      {"root", "Hips"},          {"lhipjoint", "LHipJoint"}, {"rhipjoint", "RHipJoint"}, {"lfemur", "LeftUpLeg"}, {"rfemur", "RightUpLeg"},
      {"ltibia", "LeftLeg"},     {"rtibia", "RightLeg"},     {"lfoot", "LeftFoot"},      {"rfoot", "RightFoot"},  {"ltoes", "LeftToeBase"},
      {"rtoes", "RightToeBase"}, {"lowerback", "LowerBack"}, {"upperback", "Spine"},     {"thorax", "Spine1"}};
  // Bone = (joint, its child in each skeleton); compared by direction.
  const std::vector<std::pair<std::string, std::string>> bones = {
      {"lowerneck", "Neck"},      {"upperneck", "Neck1"},      {"lhumerus", "LeftArm"}, {"rhumerus", "RightArm"},
      {"lradius", "LeftForeArm"}, {"rradius", "RightForeArm"}, {"lfemur", "LeftUpLeg"}, {"ltibia", "LeftLeg"}};
  auto pa = world_positions(amc);
  auto pb = world_positions(bvh);
  const auto ja = static_cast<std::size_t>(amc.skeleton.size()), jb = static_cast<std::size_t>(bvh.skeleton.size());
  double worst_position = 0, worst_direction = 0;
  for (int f = 0; f < amc.motion.frame_count(); ++f) {
    const Vec3* a = &pa[static_cast<std::size_t>(f) * ja];
    const Vec3* b = &pb[static_cast<std::size_t>(f + 1) * jb];
    for (const auto& [na, nb] : same_place)
      worst_position = std::max(worst_position, (a[amc.skeleton.find(na)] - b[bvh.skeleton.find(nb)]).norm());
    for (const auto& [na, nb] : bones) {
      int ca = amc.skeleton.children(amc.skeleton.find(na)).at(0), cb = bvh.skeleton.children(bvh.skeleton.find(nb)).at(0);
      Vec3 da = a[ca] - a[amc.skeleton.find(na)], db = b[cb] - b[bvh.skeleton.find(nb)];
      // Direction difference scaled to the bone: the tip distance for unit-length agreement.
      worst_direction = std::max(worst_direction, (da.normalized() - db.normalized()).norm() * da.norm());
    }
  }
  EXPECT_LT(worst_position, 0.001);
  EXPECT_LT(worst_direction, 0.001);
}

TEST(AsfAmc, SkeletonIsFoundBesideTheMotion) {
  // NN.asf beside NN_MM.amc, among other skeletons.
  fs::path amc = write_pair(asf_text, amc_text);
  write_file(amc.parent_path() / "99.asf", "not a skeleton");
  EXPECT_EQ(test::import_path(amc).skeleton.size(), 3);
  // The only .asf in the folder, whatever its name.
  fs::path lone = write_pair(asf_text, amc_text, "walker.ASF", "take_7.amc");
  EXPECT_EQ(test::import_path(lone).skeleton.size(), 3);
  // An explicit skeleton wins.
  EXPECT_EQ(test::import_path(amc, {{"skeleton", (lone.parent_path() / "walker.ASF").string()}}).skeleton.size(), 3);
}

TEST(AsfAmc, MissingSkeletonSaysHowToPassIt) {
  fs::path dir = temp_dir();
  write_file(dir / "05_01.amc", amc_text);
  Error none = error_of([&] { test::import_path(dir / "05_01.amc"); });
  EXPECT_EQ(none.code(), ErrorCode::bad_input) << "a missing skeleton is bad input (exit status 2)";
  EXPECT_NE(none.message().find("no .asf file in"), std::string::npos);
  EXPECT_NE(none.message().find("pass --skeleton FILE.asf"), std::string::npos);
  write_file(dir / "a.asf", asf_text);
  write_file(dir / "b.asf", asf_text);
  Error two = error_of([&] { test::import_path(dir / "05_01.amc"); });
  EXPECT_NE(two.message().find("2 .asf files in"), std::string::npos);
}

TEST(AsfAmc, TheAsfNamedAfterTheAmcIsFoundFirst) {
  // Collections publish pairs as backflip.asf + backflip.amc: the lookup tried the name's
  // prefixes at '_' but never the whole name ("none named after it").
  const fs::path dir = temp_dir();
  write_file(dir / "backflip.asf", test::read_file(test::sample("07.asf")));
  write_file(dir / "other.asf", test::read_file(test::sample("01.asf")));
  write_file(dir / "backflip.amc", test::read_file(test::sample("07_01.amc")));
  write_file(dir / "07_01.amc", test::read_file(test::sample("07_01.amc")));
  write_file(dir / "07.asf", test::read_file(test::sample("07.asf")));
  const Clip clip = test::import_path(dir / "backflip.amc");
  EXPECT_EQ(clip.motion.frame_count(), 316);
  EXPECT_EQ(clip.skeleton.size(), test::import_path(test::sample("07_01.amc")).skeleton.size());
  EXPECT_EQ(test::import_path(dir / "07_01.amc").motion.frame_count(), 316) << "NN.asf for NN_MM.amc still";
}

TEST(AsfAmc, ASkeletonOfNoPersonsSizeGetsAWordAndUnitSetsIt) {
  // ':units length m' over millimetre numbers stood 1,581 m tall without a word.
  std::string asf = test::read_file(test::sample("07.asf"));
  asf = replace(asf, "  length 0.45", "  length m");
  std::string scaled;
  // The same skeleton with lengths in millimetres: each bone's length times 25.4/0.45.
  std::istringstream lines(asf);
  for (std::string line; std::getline(lines, line);) {
    const auto at = line.find("length ");
    if (at != std::string::npos && line.find("length m") == std::string::npos) {
      const double v = std::stod(line.substr(at + 7));
      line = line.substr(0, at) + "length " + std::to_string(v * 25.4 / 0.45);
    }
    scaled += line + "\n";
  }
  const fs::path dir = temp_dir();
  write_file(dir / "07.asf", scaled);
  write_file(dir / "07_01.amc", test::read_file(test::sample("07_01.amc")));
  std::vector<std::string> warnings;
  Clip clip = test::import_path(dir / "07_01.amc", {}, &warnings);
  bool warned = false;
  for (const auto& w : warnings)
    warned = warned || (w.find("tall in the unit its ASF states (m)") != std::string::npos && w.find("--opt unit=mm") != std::string::npos);
  EXPECT_TRUE(warned) << (warnings.empty() ? "no warning" : warnings[0]);
  warnings.clear();
  clip = test::import_path(dir / "07_01.amc", {{"unit", "mm"}}, &warnings);
  EXPECT_EQ(clip.metadata.unit_name, "mm");
  EXPECT_NEAR(rest_height(clip.skeleton, clip.metadata.up) * clip.metadata.metres_per_unit,
              rest_height(test::import_path(test::sample("07_01.amc")).skeleton, UpAxis::y) * cmu_unit_metres, 0.01);
  EXPECT_TRUE(warnings.empty()) << warnings[0];
}

TEST(AsfAmc, CmuSixtyFpsTrialsAreRecognised) {
  std::vector<std::string> warnings;
  Clip clip = test::import_path(write_pair(asf_text, amc_text, "79.asf", "79_12.amc"), {}, &warnings);
  EXPECT_DOUBLE_EQ(clip.motion.frame_rate, 60.0);
  // One about the rate (the tiny test skeleton also earns one about its height).
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                          [](const auto& w) { return w.find("CMU lists this trial at 60") != std::string::npos; }),
            1);
  EXPECT_DOUBLE_EQ(test::import_path(write_pair(asf_text, amc_text, "136.asf", "136_18.amc")).motion.frame_rate, 120.0);
  EXPECT_DOUBLE_EQ(test::import_path(write_pair(asf_text, amc_text, "136.asf", "136_19.amc")).motion.frame_rate, 60.0);
  EXPECT_DOUBLE_EQ(test::import_path(write_pair(asf_text, amc_text), {{"fps", "100"}}).motion.frame_rate, 100.0);
}

TEST(AsfAmcBadInput, EachFailsWithAClearLocatedMessage) {
  struct Case {
    const char* name;
    std::string asf, amc, message;
  };
  const std::vector<Case> cases = {
      {"unknown bone in amc", asf_text, replace(amc_text, "upper 0\n", "uper 0\n"), "12_01.amc:9:1: unknown bone 'uper' (not in"},
      {"too few values", asf_text, replace(amc_text, "upper 90\nlower 0 0 0", "upper 90\nlower 0 0"),
       "12_01.amc:6:10: bone 'lower' has 2 values, its dof list (rx ry rz) needs 3 [amc]"},
      {"too many values", asf_text, replace(amc_text, "upper 90", "upper 90 12"),
       "12_01.amc:5:10: bone 'upper' has more than the 1 values of its dof list (rx) [amc]"},
      {"nan value", asf_text, replace(amc_text, "upper 90", "upper nan"), "12_01.amc:5:7: dof value is not a finite number: 'nan' [amc]"},
      {"word for value", asf_text, replace(amc_text, "upper 90", "upper ninety"),
       "12_01.amc:5:7: expected dof value (a number), found 'ninety' [amc]"},
      {"bone twice", asf_text, replace(amc_text, "upper 0\n", "upper 0\nupper 1\n"),
       "12_01.amc:10:1: bone 'upper' given twice in frame 2 [amc]"},
      {"frame numbers jump", asf_text, replace(amc_text, "\n2\n", "\n5\n"), "12_01.amc:7:1: frame number 5 follows 1 [amc]"},
      {"no frames", asf_text, ":FULLY-SPECIFIED\n:DEGREES\n", "12_01.amc:3:1: no frames (expected a frame number) [amc]"},
      {"empty amc", asf_text, "", "12_01.amc:1:1: empty file (expected AMC motion) [amc]"},
      {"values before a frame", asf_text, ":DEGREES\nroot 0 0 0 0 0 0\n", "12_01.amc:2:1: expected a frame number, found 'root' [amc]"},
      {"no hierarchy", asf_text.substr(0, asf_text.find(":hierarchy")), amc_text,
       "12.asf: no :hierarchy section: cannot tell how bones connect (the skeleton of 12_01.amc) [amc]"},
      {"cycle between bones", replace(asf_text, "    root upper\n    upper lower\n", "    upper lower\n    lower upper\n"), amc_text,
       "12.asf:16: cycle in :hierarchy: bone 'upper' does not lead back to the root (the skeleton of 12_01.amc) [amc]"},
      {"unknown dof", replace(asf_text, "dof rx\n", "dof rw\n"), amc_text,
       "12.asf:22:9: unknown dof 'rw' (rx ry rz tx ty tz l) (the skeleton of 12_01.amc) [amc]"},
      {"unknown bone in hierarchy", replace(asf_text, "upper lower\n", "upper lowr\n"), amc_text,
       "12.asf:39:11: unknown bone 'lowr' in :hierarchy (the skeleton of 12_01.amc) [amc]"},
      {"two parents", replace(asf_text, "upper lower\n", "upper lower\n    root lower\n"), amc_text,
       "12.asf:40:10: bone 'lower' has a second parent (the skeleton of 12_01.amc) [amc]"},
      {"bad axis order", replace(asf_text, "axis 0 0 90 XYZ", "axis 0 0 90 XYW"), amc_text,
       "12.asf:21:18: axis order must be a permutation of XYZ, found 'XYW' (the skeleton of 12_01.amc) [amc]"},
      {"bad limits", replace(asf_text, "limits (-180.0 180.0)", "limits (-180.0 wide)"), amc_text,
       "12.asf:23:12: expected a limit pair such as (-10.0 170.0), found '(-180.0 wide)' (the skeleton of 12_01.amc) [amc]"},
      {"bone without end", asf_text.substr(0, asf_text.find("  end\n  begin")), amc_text,
       "12.asf:24:1: file ends inside a bone (missing 'end') (the skeleton of 12_01.amc) [amc]"},
      {"bad angle unit", replace(asf_text, "angle deg", "angle grad"), amc_text,
       "12.asf:7:9: angle unit must be deg or rad, found 'grad' (the skeleton of 12_01.amc) [amc]"},
      {"empty asf", "", amc_text, "12.asf:1:1: empty file (expected an ASF skeleton) (the skeleton of 12_01.amc) [amc]"},
      {"asf of random bytes", std::string("\x89PNG\r\n\x1a\n", 8), amc_text, "12.asf:1:1: expected a section keyword such as :bonedata"},
  };
  for (const auto& c : cases) {
    std::string message = what(c.asf, c.amc);
    EXPECT_EQ(message.substr(0, c.message.size()), c.message) << c.name << "\n  got: " << message;
  }
}

TEST(AsfAmcBadInput, HierarchyDepthIsBounded) {
  // A chain of 300 bones: hostile files must not drive depth-dependent work without limit.
  std::string asf =
      ":version 1.10\n:name chain\n:units\n  mass 1.0\n  length 1.0\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n"
      "  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n";
  for (int b = 0; b < 300; ++b)
    asf += "  begin\n    id " + std::to_string(b + 1) + "\n    name b" + std::to_string(b) +
           "\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n  end\n";
  asf += ":hierarchy\n  begin\n    root b0\n";
  for (int b = 0; b + 1 < 300; ++b) asf += "    b" + std::to_string(b) + " b" + std::to_string(b + 1) + "\n";
  asf += "  end\n";
  const std::string message = what(asf, ":DEGREES\n1\n");
  EXPECT_NE(message.find("hierarchy nested deeper than 256 levels (at bone 'b256')"), std::string::npos) << message;
}

TEST(AsfAmcBadInput, CycleDetachedFromTheRootIsACycle) {
  std::string asf = replace(asf_text, "    root upper\n    upper lower\n", "    root upper\n");
  // lower is now defined but not placed: a warning, not an error.
  fs::path amc = write_pair(asf, ":DEGREES\n1\nupper 3\n");
  std::vector<std::string> warnings;
  Clip clip = test::import_path(amc, {}, &warnings);
  EXPECT_EQ(clip.skeleton.size(), 2);
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                          [](const auto& w) { return w.find("bone 'lower' is not in :hierarchy; ignored") != std::string::npos; }),
            1);
}

}  // namespace
}  // namespace mtk

namespace mtk {
namespace {

TEST(AsfAmc, UnitNamesOfRealExportersAreAccepted) {
  for (const auto& [unit, metres] : {std::pair{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}}) {
    SCOPED_TRACE(unit);
    const std::string asf = replace(replace(asf_text, "length 1.0", std::string("length ") + unit), "mass 1.0", "mass kg");
    const Clip clip = test::import_path(write_pair(asf, amc_text));
    EXPECT_EQ(clip.metadata.metres_per_unit, metres);
    EXPECT_EQ(clip.metadata.unit_name, unit);
  }
  // A number keeps Acclaim's meaning: (1/N) inch.
  EXPECT_EQ(test::import_path(write_pair(asf_text, amc_text)).metadata.metres_per_unit, 0.0254);
  EXPECT_NE(what(replace(asf_text, "length 1.0", "length furlong"), amc_text).find("expected length unit (a number, or m, cm, mm, in)"),
            std::string::npos);
}

TEST(AsfAmc, DirectionsThatAreNotUnitLengthAreNormalisedWithAWarning) {
  const Clip unit = test::import_path(write_pair(asf_text, amc_text));
  std::vector<std::string> warnings;
  const Clip scaled = test::import_path(write_pair(replace(asf_text, "direction 1 0 0", "direction 5 0 0"), amc_text), {}, &warnings);
  EXPECT_TRUE(scaled.skeleton[2].offset.isApprox(unit.skeleton[2].offset)) << "length stays the bone's length";
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings.front().find("direction of bone 'upper' has length 5"), std::string::npos) << warnings.front();
}

}  // namespace
}  // namespace mtk
