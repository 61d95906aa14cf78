// The Assimp importer: real glTF files, mtk's own glTF exports read back, resampling, and
// files it must refuse (no animation, truncated, corrupt).
#include <mtk/clip_ops.hpp>
#include <mtk/fk.hpp>

#include "assimp_check.hpp"
#include "test_support.hpp"

#include <cstdio>

namespace mtk {
namespace {

namespace fs = std::filesystem;

struct SharedGltf {
  const char* file;
  int joints;  // the skin's joints
};

TEST(AssimpImport, SharedGltfFilesImportMatchAssimpsSceneAndConvertToBvh) {
  auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not present; the shared glTF files are not checked";
  for (const SharedGltf& g : {SharedGltf{"CesiumMan.gltf", 19}, SharedGltf{"RiggedSimple.gltf", 2}, SharedGltf{"simple_skin.gltf", 2}}) {
    SCOPED_TRACE(g.file);
    const fs::path path = *data / "gltf" / g.file;
    std::vector<std::string> warnings;
    const Clip clip = test::import_path(path, {}, &warnings);
    EXPECT_EQ(clip.skeleton.size(), g.joints);
    EXPECT_GT(clip.motion.frame_count(), 1);
    EXPECT_EQ(clip.metadata.unit_name, "m");
    // World positions at each frame's time, against Assimp's own scene evaluated here.
    auto cmp = test::compare_with_assimp_at_frame_times(path, clip);
    ASSERT_TRUE(cmp.read) << cmp.error;
    EXPECT_EQ(cmp.joints_compared, g.joints);
    EXPECT_LT(cmp.max_error, 1e-4 * std::max(1.0, rest_height(clip.skeleton, UpAxis::y))) << "worst " << cmp.worst;
    // And on to BVH, read back in metres: the same motion.
    const Clip bvh = test::import_text(test::export_text(clip, "bvh"), "back.bvh", {{"unit", "m"}});
    WorldError e = world_position_error(clip, bvh);
    EXPECT_EQ(e.compared_joints, g.joints);
    EXPECT_LT(e.max, 1e-5) << e.joint << " @ " << e.frame;
  }
}

// Every BVH of the shared corpus, read through Assimp (--from assimp), is the motion mtk's
// own BVH importer reads: same joints, End Sites as end sites, same world positions.
TEST(AssimpImport, EverySharedBvhMatchesTheNativeImporter) {
  auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not present";
  int compared = 0;
  double worst_relative = 0;
  for (const fs::path& path : test::files_with_extension(*data, {"bvh"})) {
    SCOPED_TRACE(path.string());
    Clip native;
    std::vector<std::string> warnings;
    try {
      native = test::import_path(path, {}, &warnings);
    } catch (const Error&) {
      continue;  // the corpus keeps a few broken files on purpose; the BVH tests cover them
    }
    CollectedDiagnostics d;
    InputSource source = InputSource::from_file(path);
    Clip through_assimp = test::registry().read(test::registry().importer_for(source, "assimp"), source, {}, d);
    EXPECT_EQ(through_assimp.skeleton.size(), native.skeleton.size());
    EXPECT_DOUBLE_EQ(through_assimp.motion.frame_rate, native.motion.frame_rate);
    // Assimp takes the declared Frames: count where a file has more lines (mtk warns).
    const int frames = std::min(through_assimp.motion.frame_count(), native.motion.frame_count());
    EXPECT_LE(std::abs(through_assimp.motion.frame_count() - native.motion.frame_count()), warnings.empty() ? 0 : 1);
    native.motion = native.motion.slice(0, frames);
    through_assimp.motion = through_assimp.motion.slice(0, frames);
    WorldError e = world_position_error(native, through_assimp);
    EXPECT_EQ(e.compared_joints, native.skeleton.size());
    // Assimp holds BVH values as floats: agreement to float precision of the largest
    // coordinate (1.7e-6 at worst over the corpus, measured); a frame sampled between
    // keys or a misplaced joint is orders of magnitude off.
    const Bounds b = world_bounds(native);
    const double scale =
        std::max({b.max.cwiseAbs().maxCoeff(), b.min.cwiseAbs().maxCoeff(), rest_height(native.skeleton, native.metadata.up)});
    EXPECT_LT(e.max, 1e-5 * scale) << e.joint << " @ " << e.frame;
    worst_relative = std::max(worst_relative, e.max / scale);
    int end_sites = 0, native_end_sites = 0;
    for (const Joint& j : through_assimp.skeleton.joints) end_sites += j.end_site.has_value();
    for (const Joint& j : native.skeleton.joints) native_end_sites += j.end_site.has_value();
    EXPECT_EQ(end_sites, native_end_sites);
    ++compared;
  }
  EXPECT_GT(compared, 20);
  RecordProperty("files", compared);
  RecordProperty("worst_relative_error", std::to_string(worst_relative));
  std::printf("%d files; worst distance %.3g of the largest coordinate\n", compared, worst_relative);
}

TEST(AssimpImport, MtkGltfExportsReadBackWithinOneMillimetre) {
  const fs::path dir = test::temp_dir();
  for (const char* sample : {"01_01.amc", "09_06.bvh"}) {
    SCOPED_TRACE(sample);
    const Clip source = test::import_path(test::sample(sample));
    Clip expected = source;
    change_basis(expected, up_axis_conversion(expected.metadata.up, UpAxis::y));
    scale_lengths(expected, expected.metadata.metres_per_unit);
    for (const char* name : {"x.glb", "x.gltf"}) {
      test::export_path(source, dir / name);
      const Clip back = test::import_path(dir / name);
      EXPECT_EQ(back.motion.frame_count(), source.motion.frame_count());
      EXPECT_DOUBLE_EQ(back.motion.frame_rate, source.motion.frame_rate);
      int end_sites = 0;
      for (const Joint& j : back.skeleton.joints) end_sites += j.end_site.has_value();
      EXPECT_GT(end_sites, 0) << "bone tips read back as end sites";
      WorldError e = world_position_error(expected, back);
      EXPECT_EQ(e.compared_joints, source.skeleton.size());
      EXPECT_LT(e.max, 1e-3) << e.joint << " @ " << e.frame;
    }
  }
}

TEST(AssimpImport, FrameRateIsTheSourceKeySpacingUnlessTheFpsOptionSaysOtherwise) {
  auto data = test::shared_data();
  if (!data) GTEST_SKIP() << "../shared/data not present";
  const fs::path path = *data / "gltf" / "CesiumMan.gltf";
  const Clip source_rate = test::import_path(path);
  EXPECT_DOUBLE_EQ(source_rate.motion.frame_rate, 24.0);  // its keys lie on a 1/24 s grid (stored as floats)
  const Clip at_60 = test::import_path(path, {{"fps", "60"}});
  EXPECT_DOUBLE_EQ(at_60.motion.frame_rate, 60.0);
  EXPECT_NEAR(at_60.motion.duration(), source_rate.motion.duration(), 1.0 / 24);
  auto cmp = test::compare_with_assimp_at_frame_times(path, at_60);
  EXPECT_LT(cmp.max_error, 1e-4) << cmp.worst;
  Error e = test::error_of([&] { test::import_path(path, {{"fps", "fast"}}); });
  EXPECT_EQ(e.code(), ErrorCode::usage);
  e = test::error_of([&] { test::import_path(path, {{"animation", "dance"}}); });
  EXPECT_NE(std::string(e.what()).find("no animation 'dance'"), std::string::npos) << e.what();
}

// A valid glTF with a triangle and no animation.
const char* mesh_only_gltf = R"({
  "asset": {"version": "2.0"},
  "scenes": [{"nodes": [0]}], "scene": 0,
  "nodes": [{"mesh": 0, "name": "triangle"}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}]
})";

TEST(AssimpImport, FilesWithoutAnimationAreRefusedClearly) {
  const fs::path dir = test::temp_dir();
  test::write_file(dir / "triangle.gltf", mesh_only_gltf);
  Error e = test::error_of([&] { test::import_path(dir / "triangle.gltf"); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input);
  EXPECT_NE(std::string(e.what()).find("no animation"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("triangle.gltf"), std::string::npos) << e.what();
  // Any other Assimp format with --from assimp: a Wavefront OBJ mesh.
  test::write_file(dir / "triangle.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  e = test::error_of([&] { test::import_path(dir / "triangle.obj", {}); });
  EXPECT_EQ(e.code(), ErrorCode::bad_input) << "no importer claims .obj by extension";
  auto r = test::run_mtk({"convert", "--from", "assimp", (dir / "triangle.obj").string(), (dir / "out.bvh").string()});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("no animation"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.bvh"));
}

TEST(AssimpImport, TruncatedAndCorruptGlbFailWithNoOutput) {
  const fs::path dir = test::temp_dir();
  const Clip source = test::import_path(test::sample("09_06.bvh"));
  test::export_path(source, dir / "walk.glb");
  const std::string bytes = test::read_file(dir / "walk.glb");
  struct Broken {
    std::string name;
    std::string bytes;
  };
  std::string corrupt = bytes;
  for (std::size_t i = 20; i < 400; ++i) corrupt[i] = '#';  // the JSON chunk
  std::string wrong_length = bytes;
  wrong_length[8] = static_cast<char>(0xff);  // declared total length
  for (const Broken& b : {Broken{"half.glb", bytes.substr(0, bytes.size() / 2)}, Broken{"header.glb", bytes.substr(0, 16)},
                          Broken{"corrupt.glb", corrupt}, Broken{"length.glb", wrong_length}}) {
    SCOPED_TRACE(b.name);
    test::write_file(dir / b.name, b.bytes);
    Error e = test::error_of([&] { test::import_path(dir / b.name); });
    EXPECT_EQ(e.code(), ErrorCode::bad_input) << e.what();
    EXPECT_NE(std::string(e.what()).find(b.name), std::string::npos) << e.what();
    auto r = test::run_mtk({"convert", (dir / b.name).string(), (dir / (b.name + ".bvh")).string()});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_FALSE(fs::exists(dir / (b.name + ".bvh")));
  }
}

}  // namespace
}  // namespace mtk
