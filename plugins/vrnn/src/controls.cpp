#include "controls.hpp"

#include "dataset.hpp"
#include "model_file.hpp"

#include <algorithm>
#include <cmath>

namespace mtk::vrnn {

std::vector<std::string> control_names() {
  std::vector<std::string> names = {"target", "target_seconds_left", "target_x", "target_z", "target_sin", "target_cos", "target_height"};
  const std::vector<std::string> rotation = feature_names(FeatureKind::rotations);
  for (int k = 4; k < rotation_dims; ++k) names.push_back("target_" + rotation[static_cast<std::size_t>(k)]);
  names.insert(names.end(), {"target_velocity", "target_vx", "target_vz", "target_wy", "path"});
  for (int ahead : path_lookahead)
    for (const char* axis : {"x", "z"}) names.push_back("path_" + std::to_string(ahead) + "_" + axis);
  for (int ahead : path_lookahead)
    for (const char* part : {"sin", "cos"}) names.push_back("path_" + std::to_string(ahead) + "_" + part);
  return names;
}

int control_offset(const Model& model) { return model.controls ? feature_count(model.kind, model.contacts) : -1; }

double relative_heading(const BodyFrame& from, const BodyFrame& to) {
  // Both frames share the up axis, so from^T to is a yaw (the frames' handedness cancels).
  const Mat3 r = from.rotation.transpose() * to.rotation;
  return std::atan2(r(0, 2), r(0, 0));
}

namespace {

Vec3 in_body(const BodyFrame& frame, const Vec3& world) { return frame.rotation.transpose() * (world - frame.origin); }

}  // namespace

ArrivalTarget arrival_target(const double* rows, int stride, const std::vector<BodyFrame>& bodies, int frames, int at, bool with_velocity) {
  ArrivalTarget target;
  target.frame = bodies[static_cast<std::size_t>(at)];
  const double* row = rows + static_cast<std::size_t>(at) * static_cast<std::size_t>(stride);
  target.height = row[rotation_root_y];
  std::copy(row + 4, row + rotation_dims, target.pose.begin());
  if (with_velocity && at + 1 < frames) {
    const double* next = row + stride;
    target.has_velocity = true;
    target.velocity = {next[rotation_vx], next[rotation_vz], next[rotation_wy]};
  }
  return target;
}

void target_controls(const Model& model, const BodyFrame& current, const ArrivalTarget& target, int frames_left, float* out) {
  const Vec3 offset = in_body(current, target.frame.origin);
  const double turn = relative_heading(current, target.frame);
  out[control_target] = 1;
  out[control_seconds_left] = static_cast<float>(frames_left / feature_fps);
  out[control_target_x] = static_cast<float>(offset.x());
  out[control_target_z] = static_cast<float>(offset.z());
  out[control_target_sin] = static_cast<float>(std::sin(turn));
  out[control_target_cos] = static_cast<float>(std::cos(turn));
  out[control_target_height] = static_cast<float>(target.height);
  for (int k = 0; k < pose_columns; ++k)
    out[control_target_pose + k] =
        static_cast<float>((target.pose[static_cast<std::size_t>(k)] - model.mean[static_cast<std::size_t>(4 + k)]) /
                           model.stdev[static_cast<std::size_t>(4 + k)]);
  if (target.has_velocity) {
    out[control_velocity] = 1;
    for (int k = 0; k < 3; ++k)
      out[control_target_velocity + k] =
          static_cast<float>((target.velocity[static_cast<std::size_t>(k)] - model.mean[static_cast<std::size_t>(1 + k)]) /
                             model.stdev[static_cast<std::size_t>(1 + k)]);
  }
}

void path_controls(const BodyFrame& current, const std::array<BodyFrame, 3>& ahead, float* out) {
  out[control_path] = 1;
  for (std::size_t k = 0; k < ahead.size(); ++k) {
    const Vec3 at = in_body(current, ahead[k].origin);
    const double turn = relative_heading(current, ahead[k]);
    out[control_path_points + 2 * k] = static_cast<float>(at.x());
    out[control_path_points + 2 * k + 1] = static_cast<float>(at.z());
    out[control_path_headings + 2 * k] = static_cast<float>(std::sin(turn));
    out[control_path_headings + 2 * k + 1] = static_cast<float>(std::cos(turn));
  }
}

void window_controls(const Dataset& data, int clip, int first, const Model& model, const ControlDraw& draw, float* out, int stride) {
  const Dataset::ClipFeatures& c = data.clips[static_cast<std::size_t>(clip)];
  for (int t = 0; t < data.window; ++t)
    std::fill_n(out + static_cast<std::size_t>(t) * static_cast<std::size_t>(stride), control_columns, 0.0f);
  if (draw.task < 0.2) return;
  if (draw.task < 0.6) {
    // A target 6 to 80 frames after the window's first frame (transitions of up to 45
    // frames after 10 of context, and longer), within the clip.
    const int at = std::min(c.frames - 1, first + 6 + static_cast<int>(draw.pick % 75));
    const ArrivalTarget target = arrival_target(c.features.data(), data.dims, c.bodies, c.frames, at, (draw.pick >> 32) % 2 == 0);
    for (int t = 0; t < data.window && first + t < at; ++t)
      target_controls(model, c.bodies[static_cast<std::size_t>(first + t)], target, at - first - t,
                      out + static_cast<std::size_t>(t) * static_cast<std::size_t>(stride));
    return;
  }
  for (int t = 0; t < data.window; ++t) {
    const int f = first + t;
    if (f + path_lookahead.back() >= c.frames) break;  // the clip's own path ends there
    std::array<BodyFrame, 3> ahead;
    for (std::size_t k = 0; k < ahead.size(); ++k) ahead[k] = c.bodies[static_cast<std::size_t>(f + path_lookahead[k])];
    path_controls(c.bodies[static_cast<std::size_t>(f)], ahead, out + static_cast<std::size_t>(t) * static_cast<std::size_t>(stride));
  }
}

}  // namespace mtk::vrnn
