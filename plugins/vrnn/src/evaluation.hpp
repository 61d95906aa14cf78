#pragma once
// `mtk eval vrnn`: how well a model fits held-out clips, and how the clips `mtk synth vrnn`
// writes compare with real motion. Both sides are measured on files: generated clips are
// made through the registry exactly as `mtk synth vrnn` makes them (starts, sampling,
// decoding, smoothing, grounding, foot locks) and written as BVH; real clips are the
// held-out files converted as `mtk convert --filter retarget --filter resample:fps=30
// --filter units:to=m` converts them and written as BVH. Every figure is computed on the
// positions read back from those BVH files. The split is by clip (the model's stored test
// clips when the data hold them). tests/tools/motion_figures.py computes the same figures
// in NumPy from the files `--save` keeps.
//
// Definitions (p: world positions of the 19 rig joints read back from the file, metres, Y
// up, 30 fps; a clip is cut into whole windows of 128 frames, hop 128; generated clips are
// one window each; the floor of a clip is the 5th percentile of its foot joints' heights
// (LeftFoot, LeftToeBase, RightFoot, RightToeBase) over all its frames):
//   reconstruction, KL per frame: the training loss terms on the test windows
//     (standardized features, one noise sample), divided by the window length.
//   jerk: mean over frames and joints of |p(t) - 3p(t-1) + 3p(t-2) - p(t-3)| * 30^3, per
//     window, averaged over windows; for all joints and per group: legs (both hips, knees,
//     ankles, toes), spine and head (Hips, Spine, Spine1, Neck1, Head), arms (shoulders,
//     elbows, hands). Ratio = generated / real.
//   speed: mean joint speed |dp/dt| of a window, averaged over windows.
//   jerk per speed: a window's jerk of root-relative positions (p_j - p_Hips, all joints)
//     over its speed; compared by the medians over windows, and as the share of generated
//     windows above the real windows' 75th percentile.
//   high-frequency share: of the spectral energy (DFT per window, mean removed, DC left
//     out) of root-relative positions, the share at >= 5 Hz, summed over windows.
//   foot skating: share of (foot joint, frame t >= 1) pairs whose joint is within 5 cm of
//     the floor at t-1 and at t and moves over the ground (x, z) faster than 0.5 m/s
//     from t-1 to t.
//   floating / penetration: share of frames whose lowest foot joint is more than 5 cm
//     above / 2 cm below the floor.
//   diversity: mean over pairs of windows (i, i + n/2) of the mean over frames of the
//     Euclidean distance between their features; ratio = generated / real.
//   Frechet distance: between Gaussians fitted to per-frame features, |mu_a - mu_b|^2 +
//     tr(S_a + S_b - 2 (S_a S_b)^1/2); the baseline is held-out real against training real.
//     Features for both are the paper's 58 of each window's positions (features.hpp; the
//     floor is the window's lowest joint at its first frame), standardized by the
//     training windows (population deviation), whatever the model's own features.
//   bone-length error: relative deviation of the model's own output (positions before any
//     fit) from the rig's bone lengths; pose fit error: joints of the fitted rig against
//     those positions (0 for rotation models: they are posed by forward kinematics).
//   long horizon: the same on the last 128 frames of long generations (floor: the whole
//     generation's).
//   Ratios are given against the held-out clips ("ratios") and against the training
//   clips ("ratios_to_training").

#include "dataset.hpp"
#include "model_file.hpp"

#include <mtk/options.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <span>

namespace mtk {
class Registry;
class Synthesizer;
}  // namespace mtk

namespace mtk::vrnn {

struct EvaluationOptions {
  int threads = 1;
  int samples = 0;  // generated windows; 0: as many as test windows, at least 1024
  std::uint64_t seed = 1;
  double smooth_hz = 0;  // what the synthesizer options give, for the report
  bool ground = true;
  double temperature = 1.0;
  int long_frames = 1000;  // 0: no long-horizon check
  int long_samples = 64;
  // Where the clips come from and go: the synthesizer, its options (as `mtk synth` gets
  // them), and the registry's BVH exporter and importer.
  const Registry* registry = nullptr;
  const Synthesizer* synthesizer = nullptr;
  OptionValues synthesis_options;
  Diagnostics* diagnostics = nullptr;  // warnings of writing and reading the files
  // When set, the BVH files measured are kept there: generated/, long/, real/, train/.
  std::filesystem::path save;
};

// The figures of one set of windows.
struct MotionStatistics {
  int windows = 0;
  double jerk = 0, jerk_legs = 0, jerk_spine_head = 0, jerk_arms = 0, speed = 0;
  double jerk_per_speed_median = 0, jerk_per_speed_p25 = 0, jerk_per_speed_p75 = 0;
  std::vector<double> jerk_per_speed;  // per window
  double high_frequency_share = 0, foot_skating = 0, floating = 0, penetration = 0, diversity = 0;
  nlohmann::json to_json() const;
};

// A window of a clip read back from its file: 128 x 19 positions and the clip's floor.
struct MeasuredWindow {
  std::vector<Vec3> positions;
  double floor = 0;
};

struct Evaluation {
  int test_windows = 0, train_windows = 0, generated_windows = 0, window = 0, test_clips = 0, train_clips = 0, long_frames = 0,
      long_samples = 0;
  int train_real_windows = 0;  // whole windows of the training files (the Frechet baseline's)
  double reconstruction_per_frame = 0, kl_per_frame = 0, negative_elbo = 0;
  // real: the held-out clips (the targets' reference); training: the training clips, a
  // larger sample of real motion (the held-out trials are few, and a set's style moves
  // its jerk by up to 1.8x).
  MotionStatistics real, training, generated, long_horizon;
  double frechet = 0, frechet_baseline = 0, frechet_long = 0;
  double fit_error_mean = 0, fit_error_max = 0, bone_error_mean = 0, bone_error_max = 0;
  bool bones_from_files = false;  // rotation models: bone errors of the files read back
  double smooth_hz = 0, temperature = 1;
  bool ground = true;
  int distinct_starts = 0;  // of the generated clips
  double frechet_ratio() const { return frechet_baseline > 0 ? frechet / frechet_baseline : 0; }
  nlohmann::json to_json() const;
  std::string to_table() const;
};

// The q-th quantile of `v`, linearly interpolated between order statistics (NumPy's default).
double quantile(std::vector<double> v, double q);
// The floor of a clip or window (frames x 19 positions): the 5th percentile of its foot
// joints' heights.
double clip_floor(std::span<const Vec3> positions);
// Whole windows of `frames` (hop `frames`) of a clip, or only its last one.
std::vector<MeasuredWindow> measured_windows(const std::vector<Vec3>& positions, int frames, bool last_only = false);
// The statistics of windows (each frames x 19) whose features (standardized) are given.
MotionStatistics motion_statistics(const std::vector<MeasuredWindow>& windows, const std::vector<Eigen::MatrixXd>& features, int frames);

// What the evaluations tell of writing and reading their files: the files are mtk's own,
// so their notes (units guessed, pose fits) are not the user's; a warning (a renamed
// joint) would be, and goes on to `to`.
struct WarningsOnly : Diagnostics {
  Diagnostics* to = nullptr;
  void warning(const std::string& message) override {
    if (to) to->warning(message);
  }
};

// What a user gets from a clip written as BVH: the file's bytes (kept as save/name when
// `save` is given), read back, in metres, Y up.
Clip through_bvh_clip(const Registry& registry, const Clip& clip, const std::filesystem::path& save, const std::string& name,
                      Diagnostics& diagnostics);

// `data` must hold its clips (DataOptions::keep_clips); it is brought to the model's features first.
Evaluation evaluate(const Model& model, Dataset& data, const EvaluationOptions& options);

}  // namespace mtk::vrnn
