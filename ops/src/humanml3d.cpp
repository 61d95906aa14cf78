#include <mtk/error.hpp>
#include <mtk/ops/humanml3d.hpp>
#include <mtk/ops/smpl_rig.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace mtk::humanml3d {

namespace {

// The dataset's constants (paramUtil.py and motion_representation.ipynb).
// t2m_raw_offsets: each bone's direction in the dataset's rest pose.
const Vec3 raw_offsets[joint_count] = {{0, 0, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, -1, 0}, {0, 1, 0},  {0, -1, 0},
                                       {0, -1, 0}, {0, 1, 0},  {0, 0, 1},  {0, 0, 1},  {0, 1, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 0, 1},
                                       {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}};
// t2m_kinematic_chain: the inverse kinematics walks these, each from the root's rotation.
const std::vector<std::vector<int>> chains = {
    {0, 2, 5, 8, 11}, {0, 1, 4, 7, 10}, {0, 3, 6, 9, 12, 15}, {9, 14, 17, 19, 21}, {9, 13, 16, 18, 20}};
// The target skeleton's bone lengths (the dataset's sample 000021, which every clip is
// rescaled to), metres, joints 1-21: measured on the dataset's own new_joints/012314.npy,
// whose bones have these lengths to 2e-6 in every frame.
const double target_lengths[joint_count] = {0,         0.1030740, 0.1098834, 0.1315682, 0.3936232, 0.3901882, 0.1431902, 0.4324330,
                                            0.4256434, 0.0573647, 0.1433818, 0.1494191, 0.2193600, 0.1374868, 0.1433828, 0.1030392,
                                            0.1316140, 0.1229844, 0.2568399, 0.2630919, 0.2660118, 0.2698763};
constexpr int lower_leg_a = 5, lower_leg_b = 8;                 // l_idx1, l_idx2
constexpr int left_feet[2] = {7, 10}, right_feet[2] = {8, 11};  // fid_l, fid_r
constexpr double contact_threshold = 0.002;                     // squared metres per frame
constexpr double forward_sigma = 20;                            // frames

// The dataset's quaternion helpers (common/quaternion.py), in (w, x, y, z).
Quat between(const Vec3& a, const Vec3& b) {  // qbetween: the rotation taking a onto b
  const Vec3 v = a.cross(b);
  const double w = std::sqrt(a.squaredNorm() * b.squaredNorm()) + a.dot(b);
  Quat q(w, v.x(), v.y(), v.z());
  if (q.norm() < 1e-12) return Quat(0, 0, 1, 0);  // opposite: half a turn about Y (the reference gives NaN)
  return q.normalized();
}
Vec3 rotate(const Quat& q, const Vec3& v) {  // qrot
  const Vec3 u(q.x(), q.y(), q.z());
  const Vec3 uv = u.cross(v), uuv = u.cross(uv);
  return v + 2 * (q.w() * uv + uuv);
}
Vec3 normalized(const Vec3& v) { return v / v.norm(); }

// scipy.ndimage.gaussian_filter1d(x, sigma, mode='nearest') along time (truncate 4).
std::vector<Vec3> gaussian_nearest(const std::vector<Vec3>& x, double sigma) {
  const int radius = static_cast<int>(4 * sigma + 0.5), n = static_cast<int>(x.size());
  std::vector<double> weights(static_cast<std::size_t>(2 * radius + 1));
  double sum = 0;
  for (int k = -radius; k <= radius; ++k) sum += weights[static_cast<std::size_t>(k + radius)] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (double& w : weights) w /= sum;
  std::vector<Vec3> out(x.size(), Vec3::Zero());
  for (int i = 0; i < n; ++i)
    for (int k = -radius; k <= radius; ++k)
      out[static_cast<std::size_t>(i)] +=
          weights[static_cast<std::size_t>(k + radius)] * x[static_cast<std::size_t>(std::clamp(i + k, 0, n - 1))];
  return out;
}

}  // namespace

std::vector<double> features(const std::vector<Vec3>& input, int frames) {
  if (frames < 2 || input.size() != static_cast<std::size_t>(frames) * joint_count)
    throw Error(ErrorCode::usage, "HumanML3D features need at least 2 frames of the 22 SMPL joints");
  const auto F = static_cast<std::size_t>(frames);
  auto at = [](std::vector<Vec3>& p, std::size_t f, int j) -> Vec3& { return p[f * joint_count + static_cast<std::size_t>(j)]; };
  std::vector<Vec3> p = input;
  const std::vector<int> parents = smpl::parents(joint_count);

  // 1. uniform_skeleton: inverse then forward kinematics onto the target's bone lengths is
  // each bone at its target length along its observed direction; the root scaled by legs.
  {
    auto length = [&](int j) { return (at(p, 0, j) - at(p, 0, parents[j])).norm(); };
    const double scale = (target_lengths[lower_leg_a] + target_lengths[lower_leg_b]) / (length(lower_leg_a) + length(lower_leg_b));
    std::vector<Vec3> uniform(p.size());
    for (std::size_t f = 0; f < F; ++f) {
      at(uniform, f, 0) = at(p, f, 0) * scale;
      for (int j = 1; j < joint_count; ++j)
        at(uniform, f, j) = at(uniform, f, parents[j]) + target_lengths[j] * normalized(at(p, f, j) - at(p, f, parents[j]));
    }
    p.swap(uniform);
  }
  // 2. On the floor, at the XZ origin, the first frame facing +Z.
  double floor = at(p, 0, 0).y();
  for (const Vec3& v : p) floor = std::min(floor, v.y());
  const Vec3 first_root = at(p, 0, 0);
  const Vec3 across0 = normalized((at(p, 0, 2) - at(p, 0, 1)) + (at(p, 0, 17) - at(p, 0, 16)));
  const Quat face = between(normalized(Vec3(0, 1, 0).cross(across0)), Vec3(0, 0, 1));
  for (Vec3& v : p) v = rotate(face, Vec3(v.x() - first_root.x(), v.y() - floor, v.z() - first_root.z()));
  const std::vector<Vec3> global = p;

  // 3. The root's rotation per frame: the dataset's inverse kinematics with the facing
  // direction (its across is the left hip minus the right, plus the right shoulder minus
  // the left, as the code has it) smoothed, and the first frame's set to identity.
  std::vector<Vec3> forward(F);
  for (std::size_t f = 0; f < F; ++f) {
    const Vec3 across = normalized((at(p, f, 1) - at(p, f, 2)) + (at(p, f, 17) - at(p, f, 16)));
    forward[f] = Vec3(0, 1, 0).cross(across);
  }
  forward = gaussian_nearest(forward, forward_sigma);
  std::vector<Quat> root(F);
  for (std::size_t f = 0; f < F; ++f) root[f] = f == 0 ? Quat::Identity() : between(normalized(forward[f]), Vec3(0, 0, 1));
  std::vector<std::array<double, 6>> rotation6(F * joint_count);
  for (std::size_t f = 0; f < F; ++f)
    for (const auto& chain : chains) {
      Quat R = root[f];
      for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
        const Quat local = R.conjugate() * between(raw_offsets[chain[k + 1]], normalized(at(p, f, chain[k + 1]) - at(p, f, chain[k])));
        const Mat3 m = local.toRotationMatrix();  // the first two columns: the continuous 6D
        rotation6[f * joint_count + static_cast<std::size_t>(chain[k + 1])] = {m(0, 0), m(1, 0), m(2, 0), m(0, 1), m(1, 1), m(2, 1)};
        R = R * local;
      }
    }
  // 4. Positions relative to the root, facing +Z (get_rifke).
  for (std::size_t f = 0; f < F; ++f) {
    const Vec3 r = at(p, f, 0);
    for (int j = 0; j < joint_count; ++j) {
      Vec3& v = at(p, f, j);
      v = rotate(root[f], Vec3(v.x() - r.x(), v.y(), v.z() - r.z()));
    }
  }

  std::vector<double> out;
  out.reserve((F - 1) * feature_count);
  for (std::size_t f = 0; f + 1 < F; ++f) {
    const Quat turn = root[f + 1] * root[f].conjugate();
    const Vec3 velocity = rotate(root[f + 1], global[(f + 1) * joint_count] - global[f * joint_count]);
    out.push_back(std::asin(std::clamp(turn.y(), -1.0, 1.0)));
    out.push_back(velocity.x());
    out.push_back(velocity.z());
    out.push_back(at(p, f, 0).y());
    for (int j = 1; j < joint_count; ++j) out.insert(out.end(), at(p, f, j).data(), at(p, f, j).data() + 3);
    for (int j = 1; j < joint_count; ++j) {
      const auto& r6 = rotation6[f * joint_count + static_cast<std::size_t>(j)];
      out.insert(out.end(), r6.begin(), r6.end());
    }
    for (int j = 0; j < joint_count; ++j) {
      const Vec3 v = rotate(
          root[f], global[(f + 1) * joint_count + static_cast<std::size_t>(j)] - global[f * joint_count + static_cast<std::size_t>(j)]);
      out.insert(out.end(), v.data(), v.data() + 3);
    }
    for (const int* feet : {left_feet, right_feet})
      for (int k = 0; k < 2; ++k) {
        const Vec3 step =
            global[(f + 1) * joint_count + static_cast<std::size_t>(feet[k])] - global[f * joint_count + static_cast<std::size_t>(feet[k])];
        out.push_back(step.squaredNorm() < contact_threshold ? 1.0 : 0.0);
      }
  }
  return out;
}

}  // namespace mtk::humanml3d
