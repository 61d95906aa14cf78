#include "generate.hpp"

#include "../model/batch.hpp"

#include <mtk/fk.hpp>
#include <mtk/signal.hpp>

#include <Eigen/SVD>

namespace mtk::vrnn {

Eigen::MatrixXd generate_features(const Model& model, int count, int frames, std::uint64_t seed) {
  const Layout layout = model.layout();
  const Dims& d = layout.dims();
  Matrix<float> eps(count, static_cast<Eigen::Index>(frames) * d.z), row(1, static_cast<Eigen::Index>(frames) * d.z), out;
  for (int i = 0; i < count; ++i) {
    Random rng(seed, stream_generation_noise, static_cast<std::uint64_t>(i));  // sequence i's noise alone
    fill_normal(row, rng);
    eps.row(i) = row;
  }
  Generator<float> generator(layout, count);
  generator.run(model.params.data(), eps, frames, model.config.standard_first_prior, out);
  Eigen::MatrixXd features = out.cast<double>();
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < feature_dims; ++k) {
      auto column = features.col(static_cast<Eigen::Index>(t) * feature_dims + k);
      column = column * model.stdev[static_cast<std::size_t>(k)] + Eigen::VectorXd::Constant(count, model.mean[static_cast<std::size_t>(k)]);
    }
  return features;
}

void smooth_positions(std::vector<Vec3>& positions, int frames, double cutoff_hz) {
  if (cutoff_hz <= 0 || frames < 2) return;
  Eigen::MatrixXd columns(frames, 3 * rig_joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < rig_joints; ++j) columns.block<1, 3>(f, 3 * j) = positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)].transpose();
  filtfilt(butterworth_lowpass(2, cutoff_hz, feature_fps), columns, feature_fps, cutoff_hz);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < rig_joints; ++j) positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)] = columns.block<1, 3>(f, 3 * j).transpose();
}

Skeleton rig_skeleton(const Model& model) {
  Skeleton s;
  for (int j = 0; j < rig_joints; ++j) {
    Joint joint;
    joint.name = rig_names[static_cast<std::size_t>(j)];
    joint.parent = rig_parents[static_cast<std::size_t>(j)];
    joint.offset = model.rest_offsets[static_cast<std::size_t>(j)];
    if (j == hips) joint.channels = {Channel::tx, Channel::ty, Channel::tz};
    joint.channels.insert(joint.channels.end(), {Channel::rz, Channel::ry, Channel::rx});
    s.joints.push_back(std::move(joint));
  }
  for (int j : {head, left_hand, right_hand, left_toe, right_toe}) {
    const Vec3& bone = model.rest_offsets[static_cast<std::size_t>(j)];
    const double length = j == head ? 0.18 : j == left_toe || j == right_toe ? 0.06 : 0.1;
    const Vec3 direction = j == head ? Vec3(0, 1, 0) : bone.normalized();
    s[j].end_site = length * direction;
  }
  return s;
}

namespace {

// The rotation R minimizing sum |R a_i - b_i|^2 (a proper rotation).
Quat best_rotation(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  Mat3 h = Mat3::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) h += from[i] * to[i].transpose();
  Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 v = svd.matrixV(), u = svd.matrixU();
  Mat3 fix = Mat3::Identity();
  fix(2, 2) = (v * u.transpose()).determinant() < 0 ? -1 : 1;
  return Quat(Mat3(v * fix * u.transpose())).normalized();
}

}  // namespace

PoseFit fit_pose(const Model& model, const std::vector<Vec3>& positions, int frames) {
  PoseFit fit;
  Clip& clip = fit.clip;
  clip.skeleton = rig_skeleton(model);
  clip.motion = Motion(frames, rig_joints, feature_fps, {hips});
  clip.metadata.name = "vrnn";
  clip.metadata.source_format = "vrnn";
  clip.metadata.metres_per_unit = 1.0;
  clip.metadata.unit_name = "m";
  clip.metadata.up = UpAxis::y;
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
        for (int c : kids) from.push_back(model.rest_offsets[static_cast<std::size_t>(c)]), to.push_back(p[c] - p[j]);
        w = best_rotation(from, to);
      } else if (kids.size() == 1) {
        const Vec3 from = parent_world * model.rest_offsets[static_cast<std::size_t>(kids[0])], to = p[kids[0]] - p[j];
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

}  // namespace mtk::vrnn
