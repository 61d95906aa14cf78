// C3D and markers through the C++ library (and so under the sanitizers in CI): every repo
// file reads, markers survive the filters that keep them and the worker-process bytes, and
// the plugins that do not take markers say so. The numbers themselves are checked against
// NumPy in tests/python/test_c3d_import.py.
#include <mtk/detail/clip_bytes.hpp>
#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <cmath>

namespace mtk {
namespace {

namespace fs = std::filesystem;

fs::path c3d_file(const std::string& name) { return fs::path(MTK_SOURCE_DIR) / "tests" / "data" / "c3d" / name; }

Clip filtered(Clip clip, const std::string& name, const OptionValues& options) {
  CollectedDiagnostics diagnostics;
  return test::registry().apply(test::registry().filter(name), std::move(clip), options, diagnostics);
}

bool same_positions(const Markers& a, const Markers& b) {
  if (a.names != b.names || a.positions.size() != b.positions.size()) return false;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double x = a.positions[i][k], y = b.positions[i][k];
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
    }
  return true;
}

TEST(C3d, EveryRepoFileReadsWithItsMarkers) {
  struct Expected {
    const char* file;
    std::size_t markers;
    int frames;
    double rate;
    int joints;
  };
  for (const Expected& e : {Expected{"optotrak.c3d", 54, 29, 30, 0}, Expected{"dec_integer.c3d", 23, 670, 25, 0},
                            Expected{"cmu_01_01_2s.c3d", 42, 240, 120, 20}}) {
    SCOPED_TRACE(e.file);
    const Clip clip = test::import_path(c3d_file(e.file));
    EXPECT_EQ(clip.markers.count(), e.markers);
    EXPECT_EQ(clip.motion.frame_count(), e.frames);
    EXPECT_DOUBLE_EQ(clip.motion.frame_rate, e.rate);
    EXPECT_EQ(clip.skeleton.size(), e.joints);
    EXPECT_TRUE(problems(clip).empty());
  }
}

TEST(C3d, MarkersSurviveTheFiltersThatKeepThemAndTheWorkerBytes) {
  const Clip clip = test::import_path(c3d_file("cmu_01_01_2s.c3d"));
  const Clip trimmed = filtered(clip, "trim", {{"start", "10"}, {"end", "20"}});
  ASSERT_EQ(trimmed.markers.positions.size(), 10 * clip.markers.count());
  EXPECT_TRUE(same_positions(trimmed.markers, clip.markers.slice(10, 20)));
  const Clip resampled = filtered(clip, "resample", {{"fps", "30"}});
  EXPECT_EQ(resampled.markers.positions.size(), static_cast<std::size_t>(resampled.motion.frame_count()) * clip.markers.count());
  EXPECT_TRUE(same_positions(filtered(filtered(clip, "mirror", {}), "mirror", {}).markers, clip.markers));
  const Clip metres = filtered(clip, "units", {{"to", "m"}});
  EXPECT_NEAR(metres.markers.at(0, 0).x(), clip.markers.at(0, 0).x() * 0.001, 1e-12);
  // Gaps and all, through the bytes a worker process sends.
  const Clip decoded = decode_clip(encode_clip(clip), "worker");
  EXPECT_TRUE(same_positions(decoded.markers, clip.markers));
  EXPECT_EQ(decoded.markers.descriptions, clip.markers.descriptions);
}

TEST(C3d, PluginsWithoutMarkersDropThemOrRefuseMarkersAlone) {
  const Clip with_skeleton = test::import_path(c3d_file("cmu_01_01_2s.c3d"));
  CollectedDiagnostics diagnostics;
  const Clip smoothed = test::registry().apply(test::registry().filter("lowpass"), with_skeleton, {{"cutoff", "6"}}, diagnostics);
  EXPECT_TRUE(smoothed.markers.empty());
  ASSERT_FALSE(diagnostics.notes.empty());
  EXPECT_NE(diagnostics.notes.back().find("does not keep markers"), std::string::npos);

  const Clip alone = test::import_path(c3d_file("dec_integer.c3d"));
  const Error filter_error = test::error_of([&] { filtered(alone, "lowpass", {{"cutoff", "6"}}); });
  EXPECT_NE(filter_error.message().find("markers only (23 markers)"), std::string::npos) << filter_error.message();
  const Error export_error = test::error_of([&] { test::export_text(alone, "bvh"); });
  EXPECT_NE(export_error.message().find("the bvh exporter writes joints: write csv"), std::string::npos) << export_error.message();
  // CSV takes them: a gap is three empty fields.
  const std::string csv = test::export_text(test::import_path(c3d_file("optotrak.c3d")), "csv", {{"hierarchy", "false"}});
  EXPECT_EQ(csv.rfind("time,marker.Marker_1.x,marker.Marker_1.y,marker.Marker_1.z,", 0), 0u);
  EXPECT_NE(csv.find(",,,"), std::string::npos);
}

}  // namespace
}  // namespace mtk
