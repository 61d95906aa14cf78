#include "rotations.hpp"

#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/contacts.hpp>

#include <cmath>

namespace mtk::vrnn {

namespace {

// The proper rotation of the heading: columns left, up, forward (the body frame's x axis
// points to the right, which makes the frame a reflection).
Mat3 heading(const BodyFrame& frame) { return frame.rotation * Vec3(-1, 1, 1).asDiagonal(); }

}  // namespace

int feature_count(FeatureKind kind, bool contacts) {
  return (kind == FeatureKind::positions ? feature_dims : rotation_dims) + (contacts ? contact_columns : 0);
}

std::string feature_kind_name(FeatureKind kind) { return kind == FeatureKind::positions ? "positions" : "rotations"; }

std::vector<std::string> feature_names(FeatureKind kind, bool contacts) {
  std::vector<std::string> names;
  if (kind == FeatureKind::positions) {
    names = feature_names();
  } else {
    names = {"root_y", "root_vx", "root_vz", "root_wy"};
    for (int j : posed_joints)
      for (const char* k : {".r00", ".r10", ".r20", ".r01", ".r11", ".r21"})
        names.push_back(std::string(rig_names[static_cast<std::size_t>(j)]) + k);
  }
  if (contacts) names.insert(names.end(), {"left_foot_contact", "right_foot_contact"});
  return names;
}

std::vector<double> foot_contact_labels(const std::vector<Vec3>& positions) {
  const std::size_t frames = positions.size() / rig_joints;
  std::vector<Vec3> feet;
  feet.reserve(frames * foot_joints.size());
  for (std::size_t f = 0; f < frames; ++f)
    for (int j : foot_joints) feet.push_back(positions[f * rig_joints + static_cast<std::size_t>(j)]);
  const std::vector<unsigned char> flags = contact_flags(feet, foot_joints.size(), UpAxis::y, feature_fps);
  // foot_joints: left ankle, left toe, right ankle, right toe.
  std::vector<double> out(frames * contact_columns);
  for (std::size_t f = 0; f < frames; ++f) {
    const unsigned char* c = &flags[f * foot_joints.size()];
    out[f * contact_columns] = c[0] || c[1] ? 1.0 : 0.0;
    out[f * contact_columns + 1] = c[2] || c[3] ? 1.0 : 0.0;
  }
  return out;
}

std::vector<double> with_contact_columns(const std::vector<double>& rows, int dims, const std::vector<Vec3>& positions) {
  const std::size_t frames = rows.size() / static_cast<std::size_t>(dims);
  const std::vector<double> labels = foot_contact_labels(positions);
  if (labels.size() != frames * contact_columns) throw Error(ErrorCode::internal, "contact labels and features differ in frames");
  std::vector<double> out;
  out.reserve(frames * static_cast<std::size_t>(dims + contact_columns));
  for (std::size_t f = 0; f < frames; ++f) {
    out.insert(out.end(), rows.begin() + static_cast<std::ptrdiff_t>(f * static_cast<std::size_t>(dims)),
               rows.begin() + static_cast<std::ptrdiff_t>((f + 1) * static_cast<std::size_t>(dims)));
    out.insert(out.end(), labels.begin() + static_cast<std::ptrdiff_t>(f * contact_columns),
               labels.begin() + static_cast<std::ptrdiff_t>((f + 1) * contact_columns));
  }
  return out;
}

void to_six_d(const Mat3& m, double* out) {
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 3; ++r) out[3 * c + r] = m(r, c);
}

Mat3 from_six_d(const double* six) {
  const Vec3 a(six[0], six[1], six[2]), b(six[3], six[4], six[5]);
  const double na = a.norm();
  if (!(na > 1e-12)) return Mat3::Identity();
  const Vec3 x = a / na;
  Vec3 y = b - x.dot(b) * x;
  const double ny = y.norm();
  if (!(ny > 1e-12)) {
    // b parallel to a: any y orthogonal to x keeps the map continuous enough for a fallback.
    y = std::abs(x.x()) < 0.9 ? Vec3(1, 0, 0).cross(x).normalized() : Vec3(0, 1, 0).cross(x).normalized();
  } else {
    y /= ny;
  }
  Mat3 m;
  m.col(0) = x, m.col(1) = y, m.col(2) = x.cross(y);
  return m;
}

Skeleton rig_skeleton(const RestOffsets& rest) {
  Skeleton s;
  for (int j = 0; j < rig_joints; ++j) {
    Joint joint;
    joint.name = rig_names[static_cast<std::size_t>(j)];
    joint.parent = rig_parents[static_cast<std::size_t>(j)];
    joint.offset = rest[static_cast<std::size_t>(j)];
    if (j == hips) joint.channels = {Channel::tx, Channel::ty, Channel::tz};
    joint.channels.insert(joint.channels.end(), {Channel::rz, Channel::ry, Channel::rx});
    s.joints.push_back(std::move(joint));
  }
  for (int j : {head, left_hand, right_hand, left_toe, right_toe}) {
    const Vec3& bone = rest[static_cast<std::size_t>(j)];
    const double length = j == head ? 0.18 : j == left_toe || j == right_toe ? 0.06 : 0.1;
    const Vec3 direction = j == head ? Vec3(0, 1, 0) : bone.normalized();
    s[j].end_site = length * direction;
  }
  return s;
}

namespace {

Clip rig_clip(const RestOffsets& rest, int frames) {
  Clip clip;
  clip.skeleton = rig_skeleton(rest);
  clip.motion = Motion(frames, rig_joints, feature_fps, {hips});
  clip.metadata.name = "vrnn";
  clip.metadata.source_format = "vrnn";
  clip.metadata.metres_per_unit = 1.0;
  clip.metadata.unit_name = "m";
  clip.metadata.up = UpAxis::y;
  return clip;
}

}  // namespace

PoseFit fit_pose(const RestOffsets& rest, const std::vector<Vec3>& positions, int frames) {
  PoseFit fit;
  fit.clip = rig_clip(rest, frames);
  Clip& clip = fit.clip;
  std::array<std::vector<int>, rig_joints> children;
  for (int j = 1; j < rig_joints; ++j) children[static_cast<std::size_t>(rig_parents[static_cast<std::size_t>(j)])].push_back(j);
  std::array<Quat, rig_joints> world;
  for (int f = 0; f < frames; ++f) {
    const Vec3* p = &positions[static_cast<std::size_t>(f) * rig_joints];
    for (int j = 0; j < rig_joints; ++j) {
      const auto& kids = children[static_cast<std::size_t>(j)];
      const int parent = rig_parents[static_cast<std::size_t>(j)];
      const Quat parent_world = parent < 0 ? Quat::Identity() : world[static_cast<std::size_t>(parent)];
      Quat w = parent_world;
      if (kids.size() > 1) {
        std::vector<Vec3> from, to;
        for (int c : kids) from.push_back(rest[static_cast<std::size_t>(c)]), to.push_back(p[c] - p[j]);
        w = best_rotation(from, to);
      } else if (kids.size() == 1) {
        const Vec3 from = parent_world * rest[static_cast<std::size_t>(kids[0])], to = p[kids[0]] - p[j];
        if (from.norm() > 1e-12 && to.norm() > 1e-12) w = (Quat::FromTwoVectors(from, to) * parent_world).normalized();
      }
      world[static_cast<std::size_t>(j)] = w;
      clip.motion.rotation(f, j) = (parent_world.conjugate() * w).normalized();
    }
    clip.motion.translation(f, 0) = p[hips];
  }
  const std::vector<Vec3> fitted = world_positions(clip);
  double sum = 0;
  for (std::size_t i = 0; i < fitted.size(); ++i) {
    const double e = (fitted[i] - positions[i]).norm();
    sum += e;
    fit.max_error = std::max(fit.max_error, e);
  }
  fit.mean_error = fitted.empty() ? 0 : sum / static_cast<double>(fitted.size());
  return fit;
}

std::vector<double> rotation_features(const RigMotion& motion, const RestOffsets& rest) {
  const int frames = motion.frames();
  const std::vector<double> paper = compute_features(motion);  // the trajectory is the paper's
  const std::vector<BodyFrame> frame = body_frames(motion);
  const PoseFit fit = fit_pose(rest, motion.positions, frames);
  std::vector<double> out(static_cast<std::size_t>(frames) * rotation_dims, 0.0);
  for (int f = 0; f < frames; ++f) {
    double* row = &out[static_cast<std::size_t>(f) * rotation_dims];
    const double* p = &paper[static_cast<std::size_t>(f) * feature_dims];
    row[rotation_root_y] = p[0], row[rotation_vx] = p[feature_vx], row[rotation_vz] = p[feature_vz], row[rotation_wy] = p[feature_wy];
    for (std::size_t k = 0; k < posed_joints.size(); ++k) {
      const int j = posed_joints[k];
      Mat3 r = fit.clip.motion.rotation(f, j).toRotationMatrix();
      if (j == hips) r = heading(frame[static_cast<std::size_t>(f)]).transpose() * r;
      to_six_d(r, row + 4 + 6 * k);
    }
  }
  return out;
}

Clip clip_from_rotation_features(const double* features, int frames, const RestOffsets& rest, const BodyFrame& first, int stride) {
  Clip clip = rig_clip(rest, frames);
  BodyFrame frame = first;
  for (int f = 0; f < frames; ++f) {
    const double* row = features + static_cast<std::size_t>(f) * static_cast<std::size_t>(stride);
    if (f > 0) advance(frame, row[rotation_vx], row[rotation_vz], row[rotation_wy]);
    for (int j = 0; j < rig_joints; ++j) clip.motion.rotation(f, j) = Quat::Identity();
    for (std::size_t k = 0; k < posed_joints.size(); ++k) {
      const int j = posed_joints[k];
      Mat3 r = from_six_d(row + 4 + 6 * k);
      if (j == hips) r = heading(frame) * r;
      clip.motion.rotation(f, j) = Quat(r).normalized();
    }
    clip.motion.translation(f, 0) = frame.origin + Vec3(0, row[rotation_root_y], 0);
  }
  return clip;
}

}  // namespace mtk::vrnn
