#pragma once
// Steering: the columns a steerable model reads beside each frame to know where it is
// asked to go. They follow the frame's features (and contact columns), are computed from
// the body's own trajectory, never predicted: in training from the real clip, in
// generation from the trajectory generated so far, written into each generated frame
// before the model reads it back. So the network is the paper's VRNN unchanged; its
// recurrence sees where the target or the path lies relative to the body, and how soon it
// must be there, and its prior and decoder learn to head for it. The columns are left out
// of the reconstruction loss (the model is not asked to predict them).
//
// Two tasks, each with a flag column (0: not asked; its other columns are then zero):
//  - in-betweening: the target frame's ground position and heading in the current body
//    frame, its hips height and pose (the rotation features, standardized), the time left
//    to reach it, and optionally its velocity (the frame after it given too);
//  - path following: where the body is to be 10, 20 and 30 frames ahead, and facing which
//    way, in the current body frame.
// A model trained with them (`mtk train vrnn --controls`) draws one task per training
// window (none, in-between to a frame of the same clip up to 80 frames ahead, or the clip's
// own future path), so one model generates freely, in-betweens and follows paths.

#include "features.hpp"
#include "rotations.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mtk::vrnn {

struct Model;
struct Dataset;

constexpr int control_target = 0;         // 1: an in-between target is set
constexpr int control_seconds_left = 1;   // time until the target frame, seconds
constexpr int control_target_x = 2;       // target ground position in the body frame (x: right, z: forward), metres
constexpr int control_target_z = 3;       //
constexpr int control_target_sin = 4;     // the target's heading relative to the body's
constexpr int control_target_cos = 5;     //
constexpr int control_target_height = 6;  // the target's hips height above the floor, metres
constexpr int control_target_pose = 7;    // its 84 rotation features, standardized as the model's
constexpr int pose_columns = rotation_dims - 4;
constexpr int control_velocity = control_target_pose + pose_columns;  // 1: its velocity is given
constexpr int control_target_velocity = control_velocity + 1;         // vx, vz, wy after it, standardized
constexpr int control_path = control_target_velocity + 3;             // 1: a path is set
constexpr int control_path_points = control_path + 1;                 // (x, z) at each look-ahead, body frame, metres
constexpr int control_path_headings = control_path_points + 6;        // (sin, cos) of the heading there
constexpr int control_columns = control_path_headings + 6;            // 108
constexpr std::array<int, 3> path_lookahead = {10, 20, 30};           // frames at 30 fps

std::vector<std::string> control_names();

// Where a model's control columns start in its frame vector, or -1 when it has none.
int control_offset(const Model& model);

// A frame to arrive at: its body frame (world), hips height and rotation features (de-
// standardized, rotation_dims - 4 of them), and the velocity the body has after it when
// known (vx, vz, wy of the frame that follows, de-standardized).
struct ArrivalTarget {
  BodyFrame frame;
  double height = 0;
  std::array<double, pose_columns> pose{};
  bool has_velocity = false;
  std::array<double, 3> velocity{};
};
// From `rows` (rotation features of a clip, `stride` apart) and its body frames: frame `at`,
// with the velocity of frame at + 1 when `with_velocity` and it exists.
ArrivalTarget arrival_target(const double* rows, int stride, const std::vector<BodyFrame>& bodies, int frames, int at, bool with_velocity);

// The control columns (control_columns floats, standardized: the model reads them as they
// are) of a frame whose body frame is `current`, `frames_left` frames before the target.
void target_controls(const Model& model, const BodyFrame& current, const ArrivalTarget& target, int frames_left, float* out);
// ... of a frame that is to be at `ahead[k]` path_lookahead[k] frames later.
void path_controls(const BodyFrame& current, const std::array<BodyFrame, 3>& ahead, float* out);

// The relative heading of `to` seen from `from`, radians (positive: turned as a positive
// yaw rate turns the body).
double relative_heading(const BodyFrame& from, const BodyFrame& to);

// Training: the controls of one window of `data` (data.window rows of control_columns,
// standardized), its task drawn by `draw` (a uniform number and a random integer).
struct ControlDraw {
  double task = 0;         // [0, 1): below 0.2 none, below 0.6 in-between, else path
  std::uint64_t pick = 0;  // the target's distance and whether its velocity is given
};
void window_controls(const Dataset& data, int clip, int first, const Model& model, const ControlDraw& draw, float* out, int stride);

}  // namespace mtk::vrnn
