// Every input fuzzing ever found a problem with stays in tests/fuzz/regressions/<target>/
// and runs here, in the normal suite (and under the sanitizers in CI).
#include "targets.hpp"

#include "test_support.hpp"

namespace mtk::fuzz {
namespace {

TEST(FuzzRegressions, EveryKeptInputIsHandled) {
  const auto root = std::filesystem::path(MTK_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  int inputs = 0;
  for (const auto& target : targets()) {
    const auto dir = root / target.name;
    ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (!entry.is_regular_file() || entry.path().filename() == "README.md") continue;
      const std::string bytes = test::read_file(entry.path());
      SCOPED_TRACE(entry.path().string());
      target.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      ++inputs;
    }
  }
  RecordProperty("inputs", inputs);
}

// The real files themselves go through the targets without trouble (the fuzzers' seeds),
// and are accepted, skeleton and frames: a seed the importer refused would start the
// fuzzer at the first check instead of deep in the parser.
TEST(FuzzRegressions, SeedsAreHandled) {
  for (const auto& [target, file] : {std::pair{"bvh", "09_06.bvh"}, std::pair{"asf", "01.asf"}, std::pair{"amc", "01_01.amc"}}) {
    const std::string bytes = test::read_file(test::sample(file));
    find_target(target)->run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const Clip clip = test::import_path(test::sample(file));
    EXPECT_GE(clip.skeleton.joints.size(), 20u) << file;
    if (std::string(target) != "asf") EXPECT_GT(clip.motion.frame_count(), 100) << file;
  }
}

}  // namespace
}  // namespace mtk::fuzz
