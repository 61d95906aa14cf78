// The SDK as an outside developer meets it: install mtk to a prefix, build
// examples/custom-plugin against that prefix only, load it into the installed mtk.
#include "test_support.hpp"

#include <nlohmann/json.hpp>

namespace mtk {
namespace {

namespace fs = std::filesystem;

int shell(const std::string& command, std::string* output = nullptr) {
  fs::path log = test::temp_dir() / "log.txt";
  int raw = std::system((command + " >" + log.string() + " 2>&1").c_str());
  if (output) *output = test::read_file(log);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

TEST(Sdk, OutsidePluginBuildsAgainstTheInstallAndLoads) {
  const fs::path work = test::temp_dir();
  const fs::path prefix = work / "prefix", build = work / "custom-build";
  std::string log;
  ASSERT_EQ(shell("'" MTK_CMAKE "' --install '" MTK_BUILD_DIR "' --prefix '" + prefix.string() + "'", &log), 0) << log;
  for (const char* installed : {"bin/mtk", "include/mtk/plugin/registry.hpp", "lib/cmake/mtk/mtkConfig.cmake"})
    EXPECT_TRUE(fs::exists(prefix / installed)) << installed;
  // Only the install prefix is given: nothing from this source tree leaks in.
  ASSERT_EQ(shell("'" MTK_CMAKE "' -S '" MTK_SOURCE_DIR "/examples/custom-plugin' -B '" + build.string() +
                      "' -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH='" + prefix.string() + "'",
                  &log),
            0)
      << log;
  ASSERT_EQ(shell("'" MTK_CMAKE "' --build '" + build.string() + "'", &log), 0) << log;
  ASSERT_TRUE(fs::exists(build / "mtk_studio.so"));

  const std::string mtk = (prefix / "bin" / "mtk").string();
  const std::string env = "MTK_PLUGIN_PATH='" + build.string() + "' ";
  ASSERT_EQ(shell(env + "'" + mtk + "' plugins", &log), 0) << log;
  EXPECT_NE(log.find("ground  shift the clip vertically"), std::string::npos) << log;
  EXPECT_NE(log.find("json-positions  [.json]"), std::string::npos);
  EXPECT_NE(log.find("mtk_studio.so (studio 1.0.0)"), std::string::npos);

  const fs::path out = work / "walk.json";
  ASSERT_EQ(
      shell(env + "'" + mtk + "' convert '" + test::sample("07_01.amc").string() + "' '" + out.string() + "' --filter ground:height=0",
            &log),
      0)
      << log;
  nlohmann::json doc = nlohmann::json::parse(test::read_file(out));
  EXPECT_EQ(doc["fps"], 120.0);
  EXPECT_EQ(doc["joints"].size(), 31u);
  ASSERT_EQ(doc["frames"].size(), 316u);
  double lowest = 1e9;
  for (const auto& frame : doc["frames"])
    for (std::size_t k = 1; k < frame.size(); k += 3) lowest = std::min(lowest, frame[k].get<double>());
  EXPECT_GT(lowest, -1e-9);  // nothing below the floor; end sites may be the lowest points
  EXPECT_LT(lowest, 0.05);

  // The install's own plugin folder is searched too, and a plugin of another ABI there is
  // refused while mtk keeps working.
  fs::copy_file(build / "mtk_studio.so", prefix / "lib" / "mtk" / "plugins" / "mtk_studio.so");
  fs::copy_file(fs::path(MTK_TEST_PLUGIN_DIR) / "wrong_abi_plugin.so", prefix / "lib" / "mtk" / "plugins" / "wrong_abi_plugin.so");
  ASSERT_EQ(shell("'" + mtk + "' plugins", &log), 0) << log;
  EXPECT_NE(log.find("ground  shift the clip vertically"), std::string::npos) << log;
  EXPECT_NE(log.find("wrong_abi_plugin.so: plugin ABI version " + std::to_string(MTK_PLUGIN_ABI_VERSION + 41) + ", this mtk needs " +
                     std::to_string(MTK_PLUGIN_ABI_VERSION)),
            std::string::npos)
      << log;
}

// libmtk as a C++ program meets it: examples/library built against the install alone (with
// CMake, and with pkg-config), reading a BVH, filtering it and writing a glb that the
// installed mtk reads back with the frames the filter chain made.
TEST(Sdk, LibraryProgramBuildsAgainstTheInstallAndRunsEveryBuiltInPlugin) {
  const fs::path work = test::temp_dir();
  const fs::path prefix = work / "prefix", build = work / "library-build";
  std::string log;
  ASSERT_EQ(shell("'" MTK_CMAKE "' --install '" MTK_BUILD_DIR "' --prefix '" + prefix.string() + "'", &log), 0) << log;
  for (const char* installed : {"include/mtk/mtk.hpp", "lib/pkgconfig/mtk.pc", "lib/libmtk.so"})
    EXPECT_TRUE(fs::exists(prefix / installed)) << installed;
  // Parser internals are not part of the SDK.
  EXPECT_FALSE(fs::exists(prefix / "include/mtk/detail"));
  ASSERT_EQ(shell("'" MTK_CMAKE "' -S '" MTK_SOURCE_DIR "/examples/library' -B '" + build.string() +
                      "' -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH='" + prefix.string() +
                      "' -DCMAKE_CXX_COMPILER='" MTK_EXAMPLE_CXX "' -DCMAKE_CXX_FLAGS='" MTK_EXAMPLE_CXX_FLAGS "'",
                  &log),
            0)
      << log;
  ASSERT_EQ(shell("'" MTK_CMAKE "' --build '" + build.string() + "'", &log), 0) << log;

  const fs::path glb = work / "walk.glb";
  ASSERT_EQ(shell("'" + (build / "filter_to_glb").string() + "' '" + test::sample("09_06.bvh").string() + "' '" + glb.string() +
                      "' lowpass:cutoff=6 resample:fps=30",
                  &log),
            0)
      << log;
  EXPECT_NE(log.find("at 30 fps"), std::string::npos) << log;
  ASSERT_EQ(shell("'" + (prefix / "bin/mtk").string() + "' info '" + glb.string() + "'", &log), 0) << log;
  EXPECT_NE(log.find("30 fps"), std::string::npos) << log;

  // A bad input gets the library's message, naming the file, and a failing status.
  const fs::path broken = work / "broken.bvh";
  test::write_file(broken, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n");
  EXPECT_NE(shell("'" + (build / "filter_to_glb").string() + "' '" + broken.string() + "' '" + (work / "x.glb").string() + "'", &log), 0);
  EXPECT_NE(log.find("broken.bvh:4:"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(work / "x.glb"));

  // pkg-config gives the same program to builds without CMake.
  const std::string pc = "PKG_CONFIG_PATH='" + (prefix / "lib/pkgconfig").string() + "' ";
  const fs::path by_pkg_config = work / "filter_to_glb_pc";
  ASSERT_EQ(
      shell(pc + "'" MTK_EXAMPLE_CXX "' " MTK_EXAMPLE_CXX_FLAGS " '" MTK_SOURCE_DIR "/examples/library/filter_to_glb.cpp' -o '" +
                by_pkg_config.string() + "' $(" + pc + "pkg-config --cflags --libs mtk) -Wl,-rpath,'" + (prefix / "lib").string() + "'",
            &log),
      0)
      << log;
  ASSERT_EQ(
      shell("'" + by_pkg_config.string() + "' '" + test::sample("09_06.bvh").string() + "' '" + (work / "pc.glb").string() + "'", &log), 0)
      << log;
  EXPECT_TRUE(fs::exists(work / "pc.glb"));
}

}  // namespace
}  // namespace mtk
