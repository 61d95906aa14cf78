// Every file of the shared corpus (../shared/data), when it is present.
#include <mtk/fk.hpp>

#include "assimp_check.hpp"
#include "test_support.hpp"

namespace mtk {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> corpus(const std::vector<std::string>& extensions) {
  auto data = test::shared_data();
  if (!data) return {};
  return test::files_with_extension(*data, extensions);
}

#define SKIP_WITHOUT_CORPUS() \
  if (!test::shared_data()) GTEST_SKIP() << "../shared/data not present; corpus tests skipped"

// Import, write BVH, read back: same frames, same world positions (1e-4 of the height);
// and Assimp reads the written file to the same positions.
TEST(Corpus, EveryBvhRoundTripsAndAssimpReadsTheResult) {
  SKIP_WITHOUT_CORPUS();
  auto files = corpus({"bvh"});
  ASSERT_GT(files.size(), 100u);
  int checked = 0;
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    Clip clip;
    ASSERT_NO_THROW(clip = test::import_path(file)) << file;
    fs::path out = test::temp_dir() / file.filename();
    CollectedDiagnostics d;
    test::registry().export_file(clip, out, "", {}, d);
    Clip back = test::import_path(out);
    ASSERT_EQ(back.motion.frame_count(), clip.motion.frame_count());
    const double height = rest_height(clip.skeleton, clip.metadata.up);
    WorldError e = world_position_error(clip, back);
    EXPECT_LT(e.max, 1e-4 * height) << e.joint << " @ " << e.frame;
    test::AssimpComparison a = test::compare_with_assimp(out, clip, 7);
    EXPECT_TRUE(a.read) << a.error;
    EXPECT_EQ(a.frames, clip.motion.frame_count());
    EXPECT_LT(a.max_error, 1e-4 * height) << a.worst;
    fs::remove(out);
    ++checked;
  }
  std::cout << "[ corpus ] " << checked << " BVH files round-tripped and read by Assimp\n";
}

TEST(Corpus, EveryAmcWithItsSkeletonImportsAndConverts) {
  SKIP_WITHOUT_CORPUS();
  auto files = corpus({"amc"});
  int imported = 0, without_skeleton = 0;
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    if (file.string().find("/_no_asf/") != std::string::npos) {
      // No skeleton exists for these: the error must say how to give one.
      Error e = test::error_of([&] { test::import_path(file); });
      EXPECT_EQ(e.code(), ErrorCode::bad_input);
      EXPECT_NE(e.message().find("--skeleton"), std::string::npos);
      ++without_skeleton;
      continue;
    }
    Clip clip;
    ASSERT_NO_THROW(clip = test::import_path(file));
    EXPECT_GT(clip.motion.frame_count(), 0);
    std::string bvh = test::export_text(clip, "bvh");
    Clip back = test::import_text(bvh, "back.bvh");
    EXPECT_LT(world_position_error(clip, back).max, 1e-4 * rest_height(clip.skeleton, UpAxis::y));
    ++imported;
  }
  EXPECT_GT(imported, 250);
  EXPECT_EQ(without_skeleton, 6);
  std::cout << "[ corpus ] " << imported << " AMC files imported and converted\n";
}

TEST(Corpus, EveryAsfSkeletonReads) {
  SKIP_WITHOUT_CORPUS();
  for (const auto& file : corpus({"asf"})) {
    SCOPED_TRACE(file.string());
    Clip clip;
    ASSERT_NO_THROW(clip = test::import_path(file));
    EXPECT_EQ(clip.skeleton.size(), 31);
  }
}

// Every clip of the corpus as an EXR animation texture and back, at both pixel types:
// FLOAT within 1e-5 of the skeleton's height. HALF within 1e-3 of the height plus what
// half's 11 significant bits cost at the clip's largest coordinate (the root position
// comes from P: sqrt(3) * 2^-12 of it, 4.3e-4): clips that travel more than about two
// heights from the origin (runs, dashes) go past 1e-3 of the height on that term alone.
TEST(Corpus, EveryClipRoundTripsThroughExr) {
  SKIP_WITHOUT_CORPUS();
  int clips = 0;
  double worst_float = 0, worst_half = 0, worst_half_near = 0;
  for (const auto& file : corpus({"amc", "bvh"})) {
    Clip clip;
    try {
      clip = test::import_path(file);
    } catch (const Error&) {
      continue;  // files without a skeleton and the broken ones kept on purpose
    }
    SCOPED_TRACE(file.string());
    const double height = rest_height(clip.skeleton, clip.metadata.up);
    const double e_float = world_position_error(clip, test::import_text(test::export_text(clip, "exr"), "back.exr")).max / height;
    const double e_half =
        world_position_error(clip, test::import_text(test::export_text(clip, "exr", {{"pixel", "half"}}), "back.exr")).max / height;
    const Bounds b = world_bounds(clip);
    const double largest = std::max(b.max.cwiseAbs().maxCoeff(), b.min.cwiseAbs().maxCoeff());
    EXPECT_LT(e_float, 1e-5);
    EXPECT_LT(e_half, 1e-3 + 4.3e-4 * largest / height) << "largest coordinate " << largest / height << " heights";
    if (largest < 2 * height) worst_half_near = std::max(worst_half_near, e_half);
    worst_float = std::max(worst_float, e_float);
    worst_half = std::max(worst_half, e_half);
    ++clips;
  }
  EXPECT_GT(clips, 350);
  std::cout << "[ corpus ] " << clips << " clips through EXR; worst error / height: float " << worst_float << ", half " << worst_half
            << " (clips within two heights of the origin: " << worst_half_near << ")\n";
}

}  // namespace
}  // namespace mtk

namespace mtk {
namespace {

TEST(Corpus, BvhUnitsAreGuessedFromTheStandingHeightNotALyingRestPose) {
  SKIP_WITHOUT_CORPUS();
  // Bandai Namco's rest poses lie along +X; their frames stand. Guessed from the rest pose
  // alone they were inches: a 3.46 m figure.
  int checked = 0;
  for (const auto& file : corpus({"bvh"})) {
    if (file.string().find("bandai-namco") == std::string::npos) continue;
    SCOPED_TRACE(file.string());
    const Clip clip = test::import_path(file);
    EXPECT_EQ(clip.metadata.unit_name, "cm");
    const double metres = standing_height(clip) * clip.metadata.metres_per_unit;
    EXPECT_GT(metres, 1.2);
    EXPECT_LT(metres, 2.1);
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST(Corpus, SalsaHeadersStateTheirRateAndAnOverrideCorrectsIt) {
  SKIP_WITHOUT_CORPUS();
  const auto file = *test::shared_data() / "cmu-bvh/beemsoft-salsa/60/60_04_scaled.bvh";
  if (!fs::exists(file)) GTEST_SKIP() << file;
  auto r = test::run_mtk({"info", file.string()});
  EXPECT_TRUE(r.out.find("frame rate:  120 fps (the file states Frame Time 0.008333") != std::string::npos) << r.out;
  const Clip at60 = test::import_path(file, {{"fps", "60"}});
  EXPECT_EQ(at60.motion.frame_rate, 60);
  EXPECT_EQ(at60.motion.frame_count(), test::import_path(file).motion.frame_count());
}

}  // namespace
}  // namespace mtk
