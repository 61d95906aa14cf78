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
  ASSERT_EQ(shell(env + "'" + mtk + "' convert '" + test::sample("07_01.amc").string() + "' '" + out.string() + "' --filter ground:height=0", &log), 0) << log;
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
  EXPECT_NE(log.find("wrong_abi_plugin.so: plugin ABI version " + std::to_string(MTK_PLUGIN_ABI_VERSION + 41) + ", this mtk needs " + std::to_string(MTK_PLUGIN_ABI_VERSION)), std::string::npos) << log;
}

}  // namespace
}  // namespace mtk
