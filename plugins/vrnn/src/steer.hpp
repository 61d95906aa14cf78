#pragma once
// Steered generation with a model that learned the control columns (controls.hpp):
// in-betweening (continue a clip and arrive at a target frame) and path following.
// `mtk synth vrnn --target/--path` and `mtk eval vrnn --task inbetween/path` both call
// these, so what is evaluated is what users get.

#include "generate.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace mtk::vrnn {

// A clip's features of the model's kind on the rig (rotations and contact columns, or the
// paper's positions); no control columns.
std::vector<double> model_features(const Model& model, const RigMotion& rig);

// `frames` rows of the model's features (model_features) with its control and action
// columns after them, zero (nothing asked), as the model reads them.
std::vector<double> with_controls(const Model& model, const double* rows, int frames);
// Sets `action`'s column in every one of such rows (de-standardized; nothing for -1 or a
// model without actions).
void with_action(const Model& model, int action, std::vector<double>& rows);

// Throws Error(usage) unless the model learned steering.
void require_controls(const Model& model, const std::string& what);

struct GenerationSettings {
  std::uint64_t seed = 0;
  int count = 1;
  double temperature = 1.0, latent_correlation = 0.0;
  int candidates = 1;  // in-betweening: each clip the best of this many drawn
  int threads = 1;
  int action = -1;             // a model with actions: the one asked (actions.hpp), -1 none
  double action_guidance = 0;  // generate_features' classifier-free guidance of the action
  DecodeOptions decode;
};

// `frames` new frames after `past` (its last `read_frames` read by the model) that arrive
// at `target`'s first frame at frame frames + 1 (pose, root position and heading; with two
// or more target frames the model is also told the velocity after it). The generated
// transition is bent onto the target exactly: its last frame's offset to the target
// (every joint's rotation, the root's position) is blended in over the transition with a
// smoothstep, zero at the junction with `past` in value and rate. Each clip holds `past`
// (when `keep_past`) and the transition, on the model's rig, in the clips' world.
std::vector<Clip> inbetween(const Model& model, const RigMotion& past, const RigMotion& target, int frames, int read_frames, bool keep_past,
                            const GenerationSettings& settings);

// The target's first frame on the model's rig (its rotation features posed by forward
// kinematics, placed in its own world): the pose in-betweening arrives at.
Clip target_pose(const Model& model, const RigMotion& target);

// A path on the ground: seconds (strictly increasing), metres in x and z of the Y-up world.
struct GroundPath {
  std::string source;
  std::vector<double> t, x, z;
};
// path.csv: a header naming t, x and z (in any order; other columns ignored), then rows of
// numbers; at least two rows; every error names the file and line. Speeds above
// max_path_speed are refused: no model here learned faster motion.
constexpr double max_path_speed = 4.0;  // m/s
GroundPath read_path(const std::filesystem::path& file);
// Body frames along the path at 30 fps, frame f at t0 + f/30 (the last point held after
// its end), facing the direction of travel turned by `facing` (radians, positive to the
// left); where the path stands still, the last direction is kept.
std::vector<BodyFrame> path_frames(const GroundPath& path, int frames, double facing);
// Clips of `frames` frames whose body follows `path` (path_frames of at least frames +
// path_frames_beyond).
constexpr int path_frames_beyond = 60;
std::vector<Clip> follow_path(const Model& model, const std::vector<BodyFrame>& path, int frames, const GenerationSettings& settings);

}  // namespace mtk::vrnn
