// glTF export: checked by its real clients. The Khronos validator (Node.js), Assimp
// reading the file back, Blender 3.4 importing it (skipped when absent), and the JSON itself.
#include <mtk/clip_ops.hpp>
#include <mtk/fk.hpp>

#include "assimp_check.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

namespace mtk {
namespace {

namespace fs = std::filesystem;

const fs::path validator_dir = fs::path(MTK_SOURCE_DIR) / "tests" / "tools";

struct Sample {
  const char* file;
  OptionValues options;
};
const std::vector<Sample>& samples() {
  static const std::vector<Sample> all = {{"01_01.amc", {}}, {"07_01.amc", {}}, {"09_06.bvh", {}}, {"09_06.bvh", {{"up", "z"}}}};
  return all;
}

// The clip as glTF must hold it: metres, Y-up.
Clip in_gltf_space(Clip clip) {
  change_basis(clip, up_axis_conversion(clip.metadata.up, UpAxis::y));
  scale_lengths(clip, clip.metadata.metres_per_unit);
  clip.metadata.up = UpAxis::y;
  clip.metadata.metres_per_unit = 1.0;
  return clip;
}

TEST(GltfExport, KhronosValidatorReportsNoErrorsForEverySample) {
  if (!test::have_tool("node") || !fs::exists(validator_dir / "node_modules" / "gltf-validator"))
    GTEST_SKIP() << "Node.js or gltf-validator missing (scripts/install-deps.sh installs it into tests/tools)";
  const fs::path dir = test::temp_dir();
  std::vector<fs::path> files;
  int n = 0;
  for (const Sample& s : samples()) {
    Clip clip = test::import_path(test::sample(s.file), s.options);
    const std::string stem = std::to_string(n++) + "_" + fs::path(s.file).stem().string();
    files.push_back(test::export_path(clip, dir / (stem + ".glb")));
    files.push_back(test::export_path(clip, dir / (stem + ".gltf")));
    files.push_back(test::export_path(clip, dir / (stem + " bin.gltf"), {{"buffer", "bin"}}));  // a space: the .bin URI is escaped
    files.push_back(test::export_path(clip, dir / (stem + "_bones.glb"), {{"mesh", "none"}}));
    files.push_back(test::export_path(clip, dir / (stem + "_reduced.glb"), {{"keys", "reduce"}, {"tolerance", "0.01"}}));
  }
  // The shared glTF files read through Assimp and written back (skeletons glTF-born:
  // rest rotations folded into the motion, one with every joint on one point).
  if (auto data = test::shared_data()) {
    for (const char* name : {"CesiumMan", "RiggedSimple", "simple_skin"}) {
      Clip clip = test::import_path(*data / "gltf" / (std::string(name) + ".gltf"));
      files.push_back(test::export_path(clip, dir / (std::string(name) + ".glb")));
    }
  }
  std::string command = "node " + (validator_dir / "validate_gltf.mjs").string();
  for (const fs::path& f : files) command += " " + test::quote(f.string());
  const test::RunResult run = test::run_command(command);
  const std::string& report = run.out;
  EXPECT_EQ(run.status, 0) << report << run.err;
  int checked = 0;
  std::size_t start = 0;
  while (start < report.size()) {
    std::size_t end = report.find('\n', start);
    if (end == std::string::npos) end = report.size();
    const std::string line = report.substr(start, end - start);
    start = end + 1;
    if (line.empty() || line[0] != '{') continue;
    auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["errors"], 0) << line;
    EXPECT_EQ(j["warnings"], 0) << line;
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(files.size())) << report;
}

TEST(GltfExport, AssimpReadsTheExportWithinOneMillimetreOfMtkFk) {
  const fs::path dir = test::temp_dir();
  for (const Sample& s : samples()) {
    SCOPED_TRACE(std::string(s.file) + (s.options.empty() ? "" : " up=z"));
    const Clip clip = test::import_path(test::sample(s.file), s.options);
    const Clip expected = in_gltf_space(clip);
    for (const char* name : {"x.glb", "x.gltf"}) {
      const fs::path path = test::export_path(clip, dir / name);
      auto cmp = test::compare_with_assimp(path, expected);
      ASSERT_TRUE(cmp.read) << cmp.error;
      EXPECT_EQ(cmp.frames, clip.motion.frame_count());
      EXPECT_EQ(cmp.joints_compared, clip.skeleton.size());
      EXPECT_LT(cmp.max_error, 1e-3) << "worst " << cmp.worst;
    }
  }
}

TEST(GltfExport, StructureIsSkinAnimationAndBody) {
  const Clip clip = test::import_path(test::sample("09_06.bvh"));
  const fs::path dir = test::temp_dir();
  const fs::path path = test::export_path(clip, dir / "walk.gltf", {{"buffer", "bin"}});
  ASSERT_TRUE(fs::exists(dir / "walk.bin"));
  auto doc = nlohmann::json::parse(test::read_file(path));
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  EXPECT_EQ(doc["buffers"][0]["uri"], "walk.bin");
  EXPECT_EQ(doc["buffers"][0]["byteLength"], fs::file_size(dir / "walk.bin"));
  const int joints = clip.skeleton.size();
  ASSERT_EQ(doc["skins"].size(), 1u);
  EXPECT_EQ(doc["skins"][0]["joints"].size(), static_cast<std::size_t>(joints));
  for (int j = 0; j < joints; ++j) EXPECT_EQ(doc["nodes"][j]["name"], clip.skeleton[j].name);
  ASSERT_EQ(doc["animations"].size(), 1u);
  const auto& animation = doc["animations"][0];
  int rotations = 0, translations = 0;
  for (const auto& c : animation["channels"]) {
    rotations += c["target"]["path"] == "rotation";
    translations += c["target"]["path"] == "translation";
  }
  EXPECT_EQ(rotations, joints);
  EXPECT_EQ(translations, static_cast<int>(clip.motion.translated_joints().size()));
  for (const auto& sampler : animation["samplers"]) EXPECT_EQ(sampler["interpolation"], "LINEAR");
  const auto& input = doc["accessors"][animation["samplers"][0]["input"].get<int>()];
  EXPECT_EQ(input["count"], clip.motion.frame_count());
  EXPECT_NEAR(input["max"][0].get<double>(), clip.motion.duration(), 1e-5);
  ASSERT_EQ(doc["meshes"].size(), 1u);
  EXPECT_TRUE(doc["meshes"][0]["primitives"][0]["attributes"].contains("JOINTS_0"));

  // Quaternions in the .bin are unit length (the validator checks this too).
  const std::string bin = test::read_file(dir / "walk.bin");
  const auto& rotation_accessor = doc["accessors"][animation["samplers"][0]["output"].get<int>()];
  const auto& view = doc["bufferViews"][rotation_accessor["bufferView"].get<int>()];
  const auto* q = reinterpret_cast<const float*>(bin.data() + view["byteOffset"].get<std::size_t>());
  for (int f = 0; f < clip.motion.frame_count(); ++f) {
    const double norm =
        std::sqrt(q[4 * f] * q[4 * f] + q[4 * f + 1] * q[4 * f + 1] + q[4 * f + 2] * q[4 * f + 2] + q[4 * f + 3] * q[4 * f + 3]);
    ASSERT_NEAR(norm, 1.0, 1e-6) << "frame " << f;
  }

  auto bones_only = nlohmann::json::parse(test::export_text(clip, "gltf", {{"mesh", "none"}}));
  EXPECT_FALSE(bones_only.contains("meshes"));
  EXPECT_FALSE(bones_only.contains("skins"));
}

TEST(GltfExport, BlenderImportsOneArmatureWithEveryBoneAndTheFrameRange) {
  if (!test::have_tool("blender")) GTEST_SKIP() << "Blender not installed (Debian package blender); this check is skipped";
  const Clip clip = test::import_path(test::sample("07_01.amc"));
  const fs::path dir = test::temp_dir();
  const fs::path path = test::export_path(clip, dir / "07_01.glb");
  const test::BlenderReport blender = test::blender_report(path);
  ASSERT_FALSE(blender.json.empty()) << blender.output;
  auto report = nlohmann::json::parse(blender.json);
  EXPECT_EQ(report["armatures"], 1);
  EXPECT_EQ(report["bones"][0], clip.skeleton.size());
  EXPECT_EQ(report["meshes"], 1);
  ASSERT_EQ(report["actions"], 1);
  // Blender keys the action in its scene's frames (24 fps unless told otherwise).
  const double fps = report["fps"].get<double>();
  EXPECT_NEAR(report["frame_ranges"][0][0].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(report["frame_ranges"][0][1].get<double>(), clip.motion.duration() * fps, 1.0);
}

TEST(GltfExport, AnEmptyClipIsRefusedAndNoFileIsLeft) {
  Clip clip = test::import_path(test::sample("09_06.bvh"));
  clip.motion = Motion(0, clip.skeleton.size(), clip.motion.frame_rate, clip.motion.translated_joints());
  const fs::path path = test::temp_dir() / "empty.glb";
  Error e = test::error_of([&] { test::export_path(clip, path); });
  EXPECT_NE(e.message().find("no frames"), std::string::npos) << e.what();
  EXPECT_FALSE(fs::exists(path));
}

// keys=reduce: each channel keeps the keys that hold every joint within the tolerance. Read
// back by Assimp (its keys interpolated by the test at the clip's frame times) and by mtk
// (which finds the clip's rate from the keys), every joint stays within it at every frame;
// a whole CMU trial shrinks over 3x at 1 cm.
TEST(GltfExport, ReducedKeysStayWithinTheToleranceAtEveryFrame) {
  const fs::path dir = test::temp_dir();
  for (const char* file : {"01_01.amc", "09_06.bvh"}) {
    SCOPED_TRACE(file);
    const Clip clip = test::import_path(test::sample(file));
    const Clip expected = in_gltf_space(clip);
    const auto all = fs::file_size(test::export_path(clip, dir / "all.glb", {{"mesh", "none"}}));
    for (const char* tolerance : {"0.001", "0.01"}) {
      SCOPED_TRACE(tolerance);
      const fs::path path = test::export_path(clip, dir / "reduced.glb", {{"mesh", "none"}, {"keys", "reduce"}, {"tolerance", tolerance}});
      const test::AssimpComparison assimp = test::compare_with_assimp_at_frame_times(path, expected);
      ASSERT_TRUE(assimp.read) << assimp.error;
      EXPECT_EQ(assimp.joints_compared, clip.skeleton.size());
      EXPECT_LE(assimp.max_error, std::stod(tolerance) + 1e-5) << "worst " << assimp.worst;
      const Clip back = test::import_path(path);
      ASSERT_EQ(back.motion.frame_count(), clip.motion.frame_count());
      EXPECT_DOUBLE_EQ(back.motion.frame_rate, clip.motion.frame_rate);
      const WorldError e = world_position_error(expected, back);
      EXPECT_EQ(e.compared_joints, clip.skeleton.size());
      EXPECT_LE(e.max, std::stod(tolerance) + 1e-5) << e.joint << " @ " << e.frame;
      EXPECT_LT(fs::file_size(path), all);
      if (std::string(file) == "01_01.amc" && std::string(tolerance) == "0.01") EXPECT_GT(all, 3 * fs::file_size(path));
    }
  }
}

}  // namespace
}  // namespace mtk
