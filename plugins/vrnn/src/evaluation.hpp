#pragma once
// `mtk eval vrnn`: how well a model fits held-out data and how its generated motion
// compares with real motion. Generated windows go through the same path as
// `mtk synth` (sampling, integration, optional low-pass, pose fit); real test windows
// are rebuilt from their features the same way, so both are measured alike.
//
// Definitions (p: world joint positions of the 19 rig joints, metres, 30 fps):
//   reconstruction, KL per frame: the training loss terms on the test split (standardized
//     features, one noise sample), divided by the window length; negative ELBO per window
//     = reconstruction + KL summed over the window (the loss as trained).
//   jerk: mean over joints and frames of |d^3 p / dt^3| (third differences times fps^3);
//     jerk ratio = generated / real.
//   high-frequency share: of the spectral energy (DFT, mean removed) of root-relative
//     positions p_j - p_Hips, the share at >= 5 Hz; ratio = generated / real.
//   foot skating: share of foot-frames (LeftFoot, LeftToeBase, RightFoot, RightToeBase)
//     within 5 cm of the floor while moving horizontally faster than 0.5 m/s.
//   diversity: mean distance between the standardized features of two windows (mean over
//     frames of the 58-d Euclidean distance), averaged over pairs; ratio = generated / real.
//   Frechet distance: between Gaussians fitted to the standardized per-frame features of
//     the generated and of the real windows, |mu_g - mu_r|^2 + tr(S_g + S_r - 2 (S_g S_r)^1/2).

#include "dataset.hpp"
#include "model_file.hpp"

#include <nlohmann/json.hpp>

namespace mtk::vrnn {

struct EvaluationOptions {
  int threads = 1;
  int samples = 0;  // generated windows; 0: as many as test windows
  std::uint64_t seed = 1;
  double smooth_hz = 0;
};

struct MotionStatistics {
  double jerk = 0, high_frequency_share = 0, foot_skating = 0, diversity = 0;
};

struct Evaluation {
  int test_windows = 0, generated_windows = 0, window = 0;
  double reconstruction_per_frame = 0, kl_per_frame = 0, negative_elbo = 0;
  MotionStatistics real, generated;
  double frechet = 0, fit_error_mean = 0, smooth_hz = 0;
  double jerk_ratio() const { return generated.jerk / real.jerk; }
  double high_frequency_ratio() const { return generated.high_frequency_share / real.high_frequency_share; }
  double diversity_ratio() const { return generated.diversity / real.diversity; }
  nlohmann::json to_json() const;
  std::string to_table() const;
};

// Statistics of windows given as world positions (each frames x 19) and standardized features.
MotionStatistics motion_statistics(const std::vector<std::vector<Vec3>>& positions, const std::vector<Eigen::MatrixXd>& features, int frames);

Evaluation evaluate(const Model& model, const Dataset& data, const EvaluationOptions& options);

}  // namespace mtk::vrnn
