#pragma once
// `mtk eval vrnn`: how well a model fits held-out clips and how its generated motion
// compares with real motion. Generated windows go through the same path as `mtk synth`
// (starts, sampling, decoding to a clip, smoothing, grounding); real windows are the
// held-out clips' own joint positions on the rig. The split is by clip (the model's
// stored test clips when the data hold them).
//
// Definitions (p: world joint positions of the 19 rig joints, metres, 30 fps; the floor
// of a real clip is its lowest joint at its first frame, as the features define it; of
// generated motion y = 0):
//   reconstruction, KL per frame: the training loss terms on the test windows
//     (standardized features, one noise sample), divided by the window length.
//   jerk: mean over joints and frames of |d^3 p / dt^3|; ratio = generated / real.
//   high-frequency share: of the spectral energy (DFT, mean removed) of root-relative
//     positions p_j - p_Hips, the share at >= 5 Hz; ratio = generated / real.
//   foot skating: share of foot-frames (LeftFoot, LeftToeBase, RightFoot, RightToeBase)
//     within 5 cm of the floor while moving horizontally faster than 0.5 m/s.
//   floating / penetration: share of frames whose lowest foot joint is more than 5 cm
//     above / 2 cm below the floor.
//   speed: mean joint speed |dp/dt|, m/s.
//   diversity: mean distance between two windows' features (mean over frames of the
//     Euclidean distance), averaged over pairs; ratio = generated / real.
//   Frechet distance: between Gaussians fitted to per-frame features, |mu_a - mu_b|^2 +
//     tr(S_a + S_b - 2 (S_a S_b)^1/2). Features for diversity and Frechet are the paper's
//     58 computed from the positions, standardized by the training clips, whatever the
//     model's own features: models of either kind are measured in the same space. The
//     baseline is held-out real against training real.
//   bone-length error: relative deviation of the model's own output (positions before any
//     fit) from the rig's bone lengths; pose fit error: joints of the fitted rig against
//     those positions (0 for rotation models: they are posed by forward kinematics).
//   long horizon: the same on the last window of long generations.

#include "dataset.hpp"
#include "model_file.hpp"

#include <nlohmann/json.hpp>

namespace mtk::vrnn {

struct EvaluationOptions {
  int threads = 1;
  int samples = 0;  // generated windows; 0: as many as test windows, at least 1024
  std::uint64_t seed = 1;
  double smooth_hz = 0;
  bool ground = true;
  double temperature = 1.0;
  int long_frames = 1000;  // 0: no long-horizon check
  int long_samples = 64;
};

struct MotionStatistics {
  double jerk = 0, high_frequency_share = 0, foot_skating = 0, diversity = 0, floating = 0, penetration = 0, speed = 0;
  nlohmann::json to_json() const;
};

struct Evaluation {
  int test_windows = 0, train_windows = 0, generated_windows = 0, window = 0, test_clips = 0, long_frames = 0, long_samples = 0;
  double reconstruction_per_frame = 0, kl_per_frame = 0, negative_elbo = 0;
  MotionStatistics real, generated, long_horizon;
  double frechet = 0, frechet_baseline = 0, frechet_long = 0;
  double fit_error_mean = 0, fit_error_max = 0, bone_error_mean = 0, bone_error_max = 0;
  double smooth_hz = 0, temperature = 1;
  bool ground = true;
  int distinct_starts = 0;  // of the generated windows
  double frechet_ratio() const { return frechet_baseline > 0 ? frechet / frechet_baseline : 0; }
  nlohmann::json to_json() const;
  std::string to_table() const;
};

// Statistics of windows given as world positions (each frames x 19, floor at y = 0) and features.
MotionStatistics motion_statistics(const std::vector<std::vector<Vec3>>& positions, const std::vector<Eigen::MatrixXd>& features,
                                   int frames);

// `data` is brought to the model's features first.
Evaluation evaluate(const Model& model, Dataset& data, const EvaluationOptions& options);

}  // namespace mtk::vrnn
