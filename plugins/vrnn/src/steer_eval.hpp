#pragma once
// `mtk eval vrnn --task inbetween` and `--task path`: steered generation measured on the
// files it writes (BVH, read back), against the held-out clips and two baselines made
// and measured the same way.
//
// In-betweening follows the LAFAN1 protocol (Harvey et al. 2020) at 30 fps: in every
// held-out clip, windows start every 40 frames; each gives 10 context frames, a
// transition of L frames (5, 15, 30, 45) and the target frame after it. Every method
// writes context + transition + target + the 3 real frames after it, on the model's rig
// (the held-out clip's pose fit to the rig: what --prime and --target make of it):
//   vrnn: mtk's in-betweening (steer.hpp), as `mtk synth vrnn --prime --target` makes it;
//   zero velocity: the last context frame held;
//   interpolation: root position linearly, every joint's rotation by slerp, from the last
//     context frame to the target.
// Figures per transition length, over the transition frames against the held-out clip:
//   position: mean over frames and joints of the world joint-position error, metres;
//   L2Q: mean over frames of the L2 norm of all joints' global-rotation quaternion
//     differences (each quaternion on the real one's hemisphere);
//   NPSS: normalized power spectrum similarity (Gopalakrishnan et al. 2019) of the global
//     quaternions over the transition (per window; the mean);
//   skating: foot skating as in evaluation.hpp, over the transition's frames;
//   last frame: mean joint distance of the last transition frame to the target;
//   junction jerk: mean jerk (evaluation.hpp) of the 3-frame stencils that cross into the
//     transition and into the target, over the same of the held-out clip.
//
// Path following: a straight line at 1.3 m/s and a circle of radius 2 m at 1 m/s, 10 s
// each; `samples` clips each; root (hips) ground position against the path (nearest point
// of the polyline): mean and max distance, speed error (mean |speed - path speed| over 1 s
// spans), foot skating; the held-out clips' skating beside it.

#include "dataset.hpp"
#include "model_file.hpp"

#include <mtk/options.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>

namespace mtk {
class Registry;
}

namespace mtk::vrnn {

struct SteerEvaluationOptions {
  const Registry* registry = nullptr;
  Diagnostics* diagnostics = nullptr;
  OptionValues synthesis_options;  // smooth, temperature, ground, ... as `mtk synth vrnn` gets them
  std::uint64_t seed = 1;
  int threads = 1;
  int samples = 16;            // path following: clips per path
  std::filesystem::path save;  // keeps the measured BVH files there when set
};

nlohmann::json evaluate_inbetween(const Model& model, Dataset& data, const SteerEvaluationOptions& options);
nlohmann::json evaluate_path(const Model& model, Dataset& data, const SteerEvaluationOptions& options);
// Actions: a classifier (actions.hpp) trained on the model's labelled training clips, as
// converted and read back, labels `samples` generated clips of 128 frames per action (as
// `mtk synth vrnn --action A` makes them, read back) and as many unasked; its accuracy on the
// held-out real clips beside. `data` is loaded in 64-frame windows.
nlohmann::json evaluate_actions(const Model& model, Dataset& data, const SteerEvaluationOptions& options);
// A report as a table.
std::string steer_table(const nlohmann::json& report);

}  // namespace mtk::vrnn
