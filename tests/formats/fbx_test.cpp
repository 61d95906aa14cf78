// FBX export: the file's record structure, Assimp's FBX importer reading every joint and
// frame at mtk's world positions, the round trip to BVH, and Blender (skipped when absent).
#include <mtk/clip_ops.hpp>
#include <mtk/fk.hpp>

#include "assimp_check.hpp"
#include "test_support.hpp"

#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include <cstring>

namespace mtk {
namespace {

namespace fs = std::filesystem;

struct Sample {
  const char* file;
  OptionValues options;
};
const std::vector<Sample>& samples() {
  // CMU ASF (Acclaim channel frames), Daz BVH (ZYX channels), and a Z-up clip.
  static const std::vector<Sample> all = {{"01_01.amc", {}}, {"07_01.amc", {}}, {"09_06.bvh", {}}, {"09_06.bvh", {{"up", "z"}}}};
  return all;
}

int end_sites(const Skeleton& skeleton) {
  int n = 0;
  for (const Joint& j : skeleton.joints) n += j.end_site ? 1 : 0;
  return n;
}

TEST(FbxExport, AssimpReadsEveryJointAndFrameAtMtksWorldPositions) {
  const fs::path dir = test::temp_dir();
  for (const Sample& s : samples()) {
    const Clip clip = test::import_path(test::sample(s.file), s.options);
    const fs::path path = test::export_path(clip, dir / (fs::path(s.file).stem().string() + (s.options.empty() ? "" : "_z") + ".fbx"));
    const double height = rest_height(clip.skeleton, clip.metadata.up);
    // Assimp's own node tree and keys, evaluated by the test: every frame.
    const test::AssimpComparison assimp = test::compare_with_assimp(path, clip);
    ASSERT_TRUE(assimp.read) << s.file << ": " << assimp.error;
    EXPECT_EQ(assimp.frames, clip.motion.frame_count()) << s.file;
    EXPECT_EQ(assimp.joints_compared, clip.skeleton.size()) << s.file;
    EXPECT_LT(assimp.max_error, 1e-4 * height) << s.file << ": worst " << assimp.worst;
    // mtk reading it back through Assimp: the same skeleton, rate, unit and up axis. (mtk's
    // own reader, which brings every file to Y up, is checked in test_fbx_import.py.)
    const Clip back = test::import_path_from(path, "assimp");
    ASSERT_EQ(back.skeleton.size(), clip.skeleton.size()) << s.file;
    for (int j = 0; j < clip.skeleton.size(); ++j) {
      EXPECT_EQ(back.skeleton[j].name, clip.skeleton[j].name);
      EXPECT_EQ(back.skeleton[j].parent, clip.skeleton[j].parent);
    }
    EXPECT_EQ(end_sites(back.skeleton), end_sites(clip.skeleton)) << s.file;
    EXPECT_EQ(back.motion.frame_count(), clip.motion.frame_count());
    EXPECT_DOUBLE_EQ(back.motion.frame_rate, clip.motion.frame_rate);
    EXPECT_NEAR(back.metadata.metres_per_unit, clip.metadata.metres_per_unit, 1e-6 * clip.metadata.metres_per_unit);
    EXPECT_EQ(back.metadata.up, clip.metadata.up) << s.file;
    const WorldError e = world_position_error(clip, back);
    EXPECT_EQ(e.compared_joints, clip.skeleton.size());
    EXPECT_LT(e.max, 1e-4 * height) << s.file << ": " << e.joint << " @ " << e.frame;
  }
}

// The box body as Assimp's FBX importer sees it: one mesh of 12 triangles per box, a bone
// per joint, every vertex weighted 1 to one bone, and each bone's offset matrix the inverse
// of its joint's rest transform (so the mesh sits on the skeleton at rest).
TEST(FbxExport, AssimpReadsTheBoxBodySkinnedToEveryJoint) {
  const fs::path dir = test::temp_dir();
  for (const char* file : {"07_01.amc", "09_06.bvh"}) {
    const Clip clip = test::import_path(test::sample(file));
    const fs::path path = test::export_path(clip, dir / (fs::path(file).stem().string() + ".fbx"));
    const double height = rest_height(clip.skeleton, clip.metadata.up);
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path.string(), 0);
    ASSERT_TRUE(scene) << file << ": " << importer.GetErrorString();
    ASSERT_EQ(scene->mNumMeshes, 1u) << file;
    const aiMesh* mesh = scene->mMeshes[0];
    EXPECT_EQ(mesh->mNumFaces % 12, 0u) << file;
    EXPECT_GE(mesh->mNumFaces, 12u * static_cast<unsigned>(clip.skeleton.size())) << file;
    ASSERT_EQ(mesh->mNumBones, static_cast<unsigned>(clip.skeleton.size())) << file;
    std::vector<double> weight(mesh->mNumVertices, 0.0);
    for (unsigned b = 0; b < mesh->mNumBones; ++b) {
      const aiBone* bone = mesh->mBones[b];
      for (unsigned k = 0; k < bone->mNumWeights; ++k) weight[bone->mWeights[k].mVertexId] += bone->mWeights[k].mWeight;
      const aiNode* node = scene->mRootNode->FindNode(bone->mName);
      ASSERT_TRUE(node) << file << ": no node for bone " << bone->mName.C_Str();
      aiMatrix4x4 global = node->mTransformation;
      for (const aiNode* n = node->mParent; n; n = n->mParent) global = n->mTransformation * global;
      const aiMatrix4x4 product = global * bone->mOffsetMatrix;
      for (unsigned r = 0; r < 3; ++r) {
        for (unsigned c = 0; c < 3; ++c) EXPECT_NEAR(product[r][c], r == c ? 1.0 : 0.0, 1e-5) << file << ": " << bone->mName.C_Str();
        EXPECT_NEAR(product[r][3], 0.0, 1e-5 * height) << file << ": " << bone->mName.C_Str();
      }
    }
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) ASSERT_NEAR(weight[v], 1.0, 1e-6) << file << ": vertex " << v;
    // mesh=none: bones only.
    const fs::path bones = test::export_path(clip, dir / (fs::path(file).stem().string() + "_bones.fbx"), {{"mesh", "none"}});
    Assimp::Importer bones_importer;
    const aiScene* bones_scene = bones_importer.ReadFile(bones.string(), 0);
    ASSERT_TRUE(bones_scene) << bones_importer.GetErrorString();
    EXPECT_EQ(bones_scene->mNumMeshes, 0u) << file;
  }
}

// ASCII FBX (format=ascii) says the same to Assimp as the binary file: every joint at
// every frame at mtk's world positions, and the skinned body.
TEST(FbxExport, AsciiGivesAssimpTheSameJointsFramesAndBody) {
  const fs::path dir = test::temp_dir();
  for (const char* file : {"07_01.amc", "09_06.bvh"}) {
    const Clip clip = test::import_path(test::sample(file));
    const fs::path path = test::export_path(clip, dir / (fs::path(file).stem().string() + "_ascii.fbx"), {{"format", "ascii"}});
    EXPECT_EQ(test::read_file(path).rfind("; FBX 7.4.0 project file\n", 0), 0u) << file;
    const double height = rest_height(clip.skeleton, clip.metadata.up);
    const test::AssimpComparison assimp = test::compare_with_assimp(path, clip);
    ASSERT_TRUE(assimp.read) << file << ": " << assimp.error;
    EXPECT_EQ(assimp.frames, clip.motion.frame_count()) << file;
    EXPECT_EQ(assimp.joints_compared, clip.skeleton.size()) << file;
    EXPECT_LT(assimp.max_error, 1e-4 * height) << file << ": worst " << assimp.worst;
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(path.string(), 0);
    ASSERT_TRUE(scene) << importer.GetErrorString();
    ASSERT_EQ(scene->mNumMeshes, 1u) << file;
    EXPECT_EQ(scene->mMeshes[0]->mNumBones, static_cast<unsigned>(clip.skeleton.size())) << file;
  }
}

// Binary FBX 7.4 as its readers expect it: the header, top-level records whose end offsets
// chain to a null record, then the footer.
TEST(FbxExport, RecordsChainFromTheHeaderToTheFooter) {
  const Clip clip = test::import_path(test::sample("07_01.amc"));
  const std::string bytes = test::read_file(test::export_path(clip, test::temp_dir() / "walk.fbx"));
  ASSERT_GT(bytes.size(), 27u);
  EXPECT_EQ(bytes.substr(0, 23), std::string("Kaydara FBX Binary  \0\x1a\0", 23));
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  EXPECT_EQ(u32(23), 7400u);
  std::vector<std::string> names;
  std::size_t at = 27;
  while (true) {
    ASSERT_LE(at + 13, bytes.size());
    const std::uint32_t end = u32(at);
    if (end == 0) break;  // the null record closing the top level
    ASSERT_GT(end, at);
    ASSERT_LE(end, bytes.size());
    names.push_back(bytes.substr(at + 13, static_cast<unsigned char>(bytes[at + 12])));
    at = end;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"FBXHeaderExtension", "Creator", "GlobalSettings", "Definitions", "Objects", "Connections",
                                             "Takes"}));
  // Footer: an id, padding to 16 bytes, the version, 120 zero bytes and 16 bytes of magic.
  const std::size_t footer = at + 13;
  EXPECT_EQ(static_cast<unsigned char>(bytes[footer]), 0xfa);
  const std::size_t version_at = bytes.size() - 16 - 120 - 4;
  EXPECT_EQ(version_at % 16, 0u);
  EXPECT_EQ(u32(version_at), 7400u);
}

TEST(FbxExport, ConvertingBackToBvhGivesTheClipWritten) {
  const fs::path dir = test::temp_dir();
  const fs::path source = test::sample("07_01.amc");
  auto r = test::run_mtk({"convert", source.string(), (dir / "walk.fbx").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  r = test::run_mtk({"convert", (dir / "walk.fbx").string(), (dir / "back.bvh").string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const Clip clip = test::import_path(source), back = test::import_path(dir / "back.bvh");
  const WorldError e = world_position_error(clip, back);
  EXPECT_EQ(e.compared_joints, clip.skeleton.size());
  EXPECT_LT(e.max, 1e-4 * rest_height(clip.skeleton, UpAxis::y)) << e.joint << " @ " << e.frame;
}

TEST(FbxExport, AnEmptyClipIsRefusedAndNoFileIsLeft) {
  Clip clip = test::import_path(test::sample("09_06.bvh"));
  clip.motion = Motion(0, clip.skeleton.size(), clip.motion.frame_rate, clip.motion.translated_joints());
  const fs::path path = test::temp_dir() / "empty.fbx";
  Error e = test::error_of([&] { test::export_path(clip, path); });
  EXPECT_NE(e.message().find("no frames"), std::string::npos) << e.what();
  EXPECT_FALSE(fs::exists(path));
}

TEST(FbxExport, BlenderImportsOneArmatureWithEveryBoneAndTheFrameRange) {
  if (!test::have_tool("blender")) GTEST_SKIP() << "Blender not installed (Debian package blender); this check is skipped";
  const fs::path dir = test::temp_dir();
  // A Y-up ASF clip and a Z-up BVH one: Blender turns each into its own Z-up metres.
  for (const Sample& s : {samples()[1], samples()[3]}) {
    const Clip clip = test::import_path(test::sample(s.file), s.options);
    const fs::path path = test::export_path(clip, dir / (fs::path(s.file).stem().string() + (s.options.empty() ? "" : "_z") + ".fbx"));
    const int frames = clip.motion.frame_count();
    const std::vector<int> sampled = {0, frames / 3, frames - 1};
    const test::BlenderReport blender = test::blender_report(path, sampled);
    ASSERT_FALSE(blender.json.empty()) << s.file << ": " << blender.output;
    auto report = nlohmann::json::parse(blender.json);
    EXPECT_EQ(report["armatures"], 1) << s.file;
    // Blender makes a bone of every LimbNode, the "_end" tips included.
    EXPECT_EQ(report["bones"][0], clip.skeleton.size() + end_sites(clip.skeleton)) << s.file;
    ASSERT_EQ(report["actions"], 1) << s.file;
    EXPECT_NEAR(report["fps"].get<double>(), clip.motion.frame_rate, 1e-6) << s.file;
    EXPECT_NEAR(report["frame_ranges"][0][1].get<double>() - report["frame_ranges"][0][0].get<double>(), frames - 1, 1e-6) << s.file;

    // Every joint's world position through Blender's importer and its own evaluation of the
    // curves, against mtk's FK in Blender's space.
    const Mat3 to_blender = up_axis_conversion(clip.metadata.up, UpAxis::z) * clip.metadata.metres_per_unit;
    const double height = rest_height(clip.skeleton, clip.metadata.up) * clip.metadata.metres_per_unit;
    const std::vector<Vec3> world = world_positions(clip);
    const auto& heads = report["heads"];
    double worst = 0;
    std::string worst_at;
    for (int j = 0; j < clip.skeleton.size(); ++j) {
      const std::string& name = clip.skeleton[j].name;
      ASSERT_TRUE(heads.contains(name)) << s.file << ": no bone " << name;
      for (std::size_t k = 0; k < sampled.size(); ++k) {
        const auto& h = heads[name][k];
        const Vec3 blender(h[0].get<double>(), h[1].get<double>(), h[2].get<double>());
        const Vec3 expected =
            to_blender *
            world[static_cast<std::size_t>(sampled[k]) * static_cast<std::size_t>(clip.skeleton.size()) + static_cast<std::size_t>(j)];
        const double e = (blender - expected).norm();
        if (e > worst) worst = e, worst_at = name + " @ " + std::to_string(sampled[k]);
      }
    }
    EXPECT_LT(worst, 1e-4 * height) << s.file << ": worst " << worst << " m at " << worst_at;
  }
}

// keys=reduce, read back by Assimp and by mtk: within the tolerance at every frame, the
// curves' linear Euler interpolation included; a whole CMU trial over 3x smaller at 1 cm.
TEST(FbxExport, ReducedKeysStayWithinTheToleranceAtEveryFrame) {
  const fs::path dir = test::temp_dir();
  for (const char* file : {"01_01.amc", "09_06.bvh"}) {
    SCOPED_TRACE(file);
    const Clip clip = test::import_path(test::sample(file));
    const auto all = fs::file_size(test::export_path(clip, dir / "all.fbx", {{"mesh", "none"}}));
    for (const char* tolerance : {"0.001", "0.01"}) {
      SCOPED_TRACE(tolerance);
      const fs::path path = test::export_path(clip, dir / "reduced.fbx", {{"mesh", "none"}, {"keys", "reduce"}, {"tolerance", tolerance}});
      const double units = std::stod(tolerance) / clip.metadata.metres_per_unit;  // the tolerance in the clip's units
      const test::AssimpComparison assimp = test::compare_with_assimp_at_frame_times(path, clip);
      ASSERT_TRUE(assimp.read) << assimp.error;
      EXPECT_EQ(assimp.joints_compared, clip.skeleton.size());
      EXPECT_LE(assimp.max_error, units * (1 + 1e-3)) << "worst " << assimp.worst;
      const Clip back = test::import_path(path);
      ASSERT_EQ(back.motion.frame_count(), clip.motion.frame_count());
      EXPECT_DOUBLE_EQ(back.motion.frame_rate, clip.motion.frame_rate);
      const WorldError e = world_position_error(clip, back);
      EXPECT_EQ(e.compared_joints, clip.skeleton.size());
      EXPECT_LE(e.max, units * (1 + 1e-3)) << e.joint << " @ " << e.frame;
      if (std::string(file) == "01_01.amc" && std::string(tolerance) == "0.01") EXPECT_GT(all, 3 * fs::file_size(path));
    }
  }
}

}  // namespace
}  // namespace mtk
