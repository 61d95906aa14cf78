#include "features.hpp"

#include <cmath>

namespace mtk::vrnn {

namespace {

const Vec3 up(0, 1, 0);

// Ry(a) as the features define it: dR(0,2) = sin a.
Mat3 yaw_matrix(double a) {
  Mat3 m;
  const double c = std::cos(a), s = std::sin(a);
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}

}  // namespace

double floor_height(const Vec3* first_pose) {
  double floor = first_pose[0].y();
  for (int j = 1; j < rig_joints; ++j) floor = std::min(floor, first_pose[j].y());
  return floor;
}

std::vector<std::string> feature_names() {
  std::vector<std::string> names = {"root_y"};
  for (int j = 1; j < rig_joints; ++j)
    for (const char* axis : {".x", ".y", ".z"}) names.push_back(std::string(rig_names[static_cast<std::size_t>(j)]) + axis);
  names.insert(names.end(), {"root_vx", "root_vz", "root_wy"});
  return names;
}

BodyFrame body_frame(const Vec3* pose, double floor, const Vec3& previous_x) {
  const Vec3 left = pose[left_arm] - pose[hips], right = pose[right_arm] - pose[hips];
  Vec3 ex = left.cross(right).cross(up);
  const double norm = ex.norm();
  ex = norm > 1e-9 ? Vec3(ex / norm) : previous_x;
  BodyFrame frame;
  frame.rotation.col(0) = ex;
  frame.rotation.col(1) = up;
  frame.rotation.col(2) = up.cross(ex);
  frame.origin = Vec3(pose[hips].x(), floor, pose[hips].z());
  return frame;
}

BodyFrame start_frame() {
  BodyFrame frame;
  frame.rotation = Vec3(-1, 1, 1).asDiagonal();  // right = -X, forward = +Z
  return frame;
}

std::vector<BodyFrame> body_frames(const RigMotion& motion) {
  const int frames = motion.frames();
  std::vector<BodyFrame> out;
  out.reserve(static_cast<std::size_t>(frames));
  if (frames == 0) return out;
  const double floor = floor_height(motion.positions.data());
  Vec3 previous_x(-1, 0, 0);
  for (int f = 0; f < frames; ++f) {
    out.push_back(body_frame(&motion.positions[static_cast<std::size_t>(f) * rig_joints], floor, previous_x));
    previous_x = out.back().rotation.col(0);
  }
  return out;
}

std::vector<double> compute_features(const RigMotion& motion) {
  const int frames = motion.frames();
  const std::vector<BodyFrame> frame = body_frames(motion);
  std::vector<double> out(static_cast<std::size_t>(frames) * feature_dims, 0.0);
  for (int f = 0; f < frames; ++f) {
    double* row = &out[static_cast<std::size_t>(f) * feature_dims];
    const Mat3 to_body = frame[static_cast<std::size_t>(f)].rotation.transpose();  // R^-1 = R^T (orthogonal)
    const Vec3& o = frame[static_cast<std::size_t>(f)].origin;
    row[0] = motion.at(f, hips).y() - o.y();
    for (int j = 1; j < rig_joints; ++j) {
      const Vec3 local = to_body * (motion.at(f, j) - o);
      for (int k = 0; k < 3; ++k) row[1 + 3 * (j - 1) + k] = local[k];
    }
    if (f == 0) continue;
    const BodyFrame& prev = frame[static_cast<std::size_t>(f) - 1];
    // dM = M_lg(t-1) M_gl(t): rotation R(t-1)^T R(t), translation R(t-1)^T (o(t) - o(t-1)).
    const Mat3 d_rotation = prev.rotation.transpose() * frame[static_cast<std::size_t>(f)].rotation;
    const Vec3 d_origin = prev.rotation.transpose() * (o - prev.origin);
    row[feature_vx] = d_origin.x();
    row[feature_vz] = d_origin.z();
    row[feature_wy] = std::atan2(d_rotation(0, 2), d_rotation(0, 0));
  }
  return out;
}

void advance(BodyFrame& frame, double dx, double dz, double wy) {
  frame.origin += frame.rotation * Vec3(dx, 0, dz);
  frame.rotation = frame.rotation * yaw_matrix(wy);
}

std::vector<Vec3> positions_from_features(const double* features, int frames, const BodyFrame& first) {
  std::vector<Vec3> out(static_cast<std::size_t>(frames) * rig_joints);
  BodyFrame frame = first;
  for (int f = 0; f < frames; ++f) {
    const double* row = features + static_cast<std::size_t>(f) * feature_dims;
    if (f > 0) advance(frame, row[feature_vx], row[feature_vz], row[feature_wy]);
    Vec3* pose = &out[static_cast<std::size_t>(f) * rig_joints];
    pose[hips] = frame.origin + Vec3(0, row[0], 0);
    for (int j = 1; j < rig_joints; ++j)
      pose[j] = frame.rotation * Vec3(row[1 + 3 * (j - 1)], row[2 + 3 * (j - 1)], row[3 + 3 * (j - 1)]) + frame.origin;
  }
  return out;
}

}  // namespace mtk::vrnn
