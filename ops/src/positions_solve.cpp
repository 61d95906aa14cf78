#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/math.hpp>
#include <mtk/ops/positions_solve.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace mtk {

Clip clip_from_positions(const std::vector<Vec3>& positions, int frames, const PositionsLayout& layout, double fps,
                         const std::string& source, PositionsFit* fit) {
  const int joints = static_cast<int>(layout.names.size());
  auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source, 0, 0}); };
  if (joints == 0 || static_cast<int>(layout.parents.size()) != joints) throw fail("the joint layout has no joints or no parent for each");
  for (int j = 0; j < joints; ++j) {
    const int p = layout.parents[static_cast<std::size_t>(j)];
    if ((j == 0) != (p < 0) || p >= j) throw fail("the joint layout is not a tree with its root first and each parent before its children");
  }
  if (frames < 1 || positions.size() != static_cast<std::size_t>(frames) * static_cast<std::size_t>(joints))
    throw fail("the positions hold " + std::to_string(positions.size()) + " points, not " + std::to_string(frames) + " frames of " +
               std::to_string(joints) + " joints");
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (!positions[i].allFinite())
      throw fail("joint " + layout.names[i % static_cast<std::size_t>(joints)] + " at frame " +
                 std::to_string(i / static_cast<std::size_t>(joints)) + " is not a finite position");
  auto at = [&](int f, int j) -> const Vec3& {
    return positions[static_cast<std::size_t>(f) * static_cast<std::size_t>(joints) + static_cast<std::size_t>(j)];
  };

  // Bone lengths: the median over frames (a few bad frames do not move it).
  std::vector<double> length(static_cast<std::size_t>(joints), 0.0), d(static_cast<std::size_t>(frames));
  for (int j = 1; j < joints; ++j) {
    const int p = layout.parents[static_cast<std::size_t>(j)];
    for (int f = 0; f < frames; ++f) d[static_cast<std::size_t>(f)] = (at(f, j) - at(f, p)).norm();
    std::nth_element(d.begin(), d.begin() + frames / 2, d.end());
    length[static_cast<std::size_t>(j)] = d[static_cast<std::size_t>(frames / 2)];
  }
  Clip clip;
  std::vector<std::vector<int>> children(static_cast<std::size_t>(joints));
  for (int j = 0; j < joints; ++j) {
    Joint joint;
    joint.name = layout.names[static_cast<std::size_t>(j)];
    joint.parent = layout.parents[static_cast<std::size_t>(j)];
    if (j == 0) joint.channels = {Channel::tx, Channel::ty, Channel::tz};
    joint.channels.insert(joint.channels.end(), {Channel::rz, Channel::ry, Channel::rx});
    if (j > 0) {
      // The rest pose is the first frame; a bone of zero length there points up.
      const Vec3 bone = at(0, j) - at(0, joint.parent);
      joint.offset = (bone.norm() > 1e-12 ? bone.normalized() : Vec3(0, 1, 0)) * length[static_cast<std::size_t>(j)];
      children[static_cast<std::size_t>(joint.parent)].push_back(j);
    }
    clip.skeleton.joints.push_back(std::move(joint));
  }
  // A joint with several children holds them in one shape (the hips and the spine on the
  // pelvis); the first frame alone would give that shape with its noise, so it is averaged
  // over the clip (Procrustes: each frame turned onto the current shape, then the mean),
  // keeping the first frame's orientation. Rigid input keeps its first frame exactly.
  {
    const int step = std::max(1, frames / 2000);
    std::vector<Vec3> from, to;
    for (int j = 0; j < joints; ++j) {
      const auto& kids = children[static_cast<std::size_t>(j)];
      if (kids.size() < 2 || frames < 2) continue;
      for (int round = 0; round < 3; ++round) {
        from.clear();
        for (int c : kids) from.push_back(clip.skeleton[c].offset);
        std::vector<Vec3> sum(kids.size(), Vec3::Zero());
        for (int f = 0; f < frames; f += step) {
          to.clear();
          for (int c : kids) to.push_back(at(f, c) - at(f, j));
          const Quat back = best_rotation(from, to).conjugate();
          for (std::size_t k = 0; k < kids.size(); ++k) sum[k] += back * to[k];
        }
        for (std::size_t k = 0; k < kids.size(); ++k) {
          Joint& child = clip.skeleton.joints[static_cast<std::size_t>(kids[k])];
          if (sum[k].norm() > 1e-12) child.offset = sum[k].normalized() * length[static_cast<std::size_t>(kids[k])];
        }
      }
    }
  }
  clip.motion = Motion(frames, joints, fps, {0});
  std::vector<Quat> world(static_cast<std::size_t>(joints));
  std::vector<Vec3> made(static_cast<std::size_t>(joints)), from, to;  // made: where the solve puts each joint
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < joints; ++j) {
      const auto& kids = children[static_cast<std::size_t>(j)];
      const int parent = layout.parents[static_cast<std::size_t>(j)];
      const Quat parent_world = parent < 0 ? Quat::Identity() : world[static_cast<std::size_t>(parent)];
      made[static_cast<std::size_t>(j)] =
          parent < 0 ? at(f, 0) : Vec3(made[static_cast<std::size_t>(parent)] + parent_world * clip.skeleton[j].offset);
      const Vec3& here = made[static_cast<std::size_t>(j)];
      Quat w = parent_world;
      if (kids.size() > 1) {
        from.clear(), to.clear();
        for (int c : kids) from.push_back(clip.skeleton[c].offset), to.push_back(at(f, c) - here);
        w = best_rotation(from, to);
      } else if (kids.size() == 1) {
        const Vec3 a = parent_world * clip.skeleton[kids[0]].offset, b = at(f, kids[0]) - here;
        if (a.norm() > 1e-12 && b.norm() > 1e-12) w = (Quat::FromTwoVectors(a, b) * parent_world).normalized();
      }
      world[static_cast<std::size_t>(j)] = w;
      clip.motion.rotation(f, j) = (parent_world.conjugate() * w).normalized();
    }
    clip.motion.translation(f, 0) = at(f, 0);
  }
  if (fit) {
    const std::vector<Vec3> made = world_positions(clip);
    fit->joint_max_error.assign(static_cast<std::size_t>(joints), 0.0);
    double sum = 0;
    for (std::size_t i = 0; i < made.size(); ++i) {
      const double e = (made[i] - positions[i]).norm();
      sum += e;
      double& worst = fit->joint_max_error[i % static_cast<std::size_t>(joints)];
      worst = std::max(worst, e);
      fit->max_error = std::max(fit->max_error, e);
    }
    fit->mean_error = made.empty() ? 0 : sum / static_cast<double>(made.size());
  }
  return clip;
}

std::size_t fill_missing_positions(std::vector<Vec3>& positions, int frames, const std::vector<std::string>& joint_names,
                                   const std::string& source) {
  const int joints = static_cast<int>(joint_names.size());
  if (frames < 1 || positions.size() != static_cast<std::size_t>(frames) * static_cast<std::size_t>(joints))
    throw Error(ErrorCode::bad_input,
                "the positions do not hold " + std::to_string(frames) + " frames of " + std::to_string(joints) + " joints",
                SourceLocation{source, 0, 0});
  auto at = [&](int f, int j) -> Vec3& {
    return positions[static_cast<std::size_t>(f) * static_cast<std::size_t>(joints) + static_cast<std::size_t>(j)];
  };
  std::size_t filled = 0;
  for (int j = 0; j < joints; ++j) {
    int last = -1;  // the last frame known so far
    for (int f = 0; f <= frames; ++f) {
      if (f < frames && !at(f, j).allFinite()) continue;
      if (f == frames && last < 0)
        throw Error(ErrorCode::bad_input, "joint " + joint_names[static_cast<std::size_t>(j)] + " has no position in any frame",
                    SourceLocation{source, 0, 0});
      // Frames last+1 .. f-1 are missing: between two known ones, or at an end.
      for (int g = last + 1; g < f; ++g, ++filled) {
        if (last < 0)
          at(g, j) = at(f, j);
        else if (f == frames)
          at(g, j) = at(last, j);
        else
          at(g, j) = at(last, j) + (at(f, j) - at(last, j)) * (static_cast<double>(g - last) / (f - last));
      }
      last = f;
    }
  }
  return filled;
}

double estimate_position_noise(const std::vector<Vec3>& positions, int frames, const PositionsLayout& layout) {
  const int joints = static_cast<int>(layout.names.size());
  if (frames < 3 || positions.size() != static_cast<std::size_t>(frames) * static_cast<std::size_t>(joints)) return 0;
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> spreads, length(static_cast<std::size_t>(frames));
  for (int j = 1; j < joints; ++j) {
    const int p = layout.parents[static_cast<std::size_t>(j)];
    for (int f = 0; f < frames; ++f)
      length[static_cast<std::size_t>(f)] =
          (positions[static_cast<std::size_t>(f * joints + j)] - positions[static_cast<std::size_t>(f * joints + p)]).norm();
    std::vector<double> sorted = length;
    const double middle = median(sorted);
    if (!(middle > 0)) continue;
    for (double& l : sorted = length) l = std::abs(l - middle);
    spreads.push_back(1.4826 * median(sorted) / std::sqrt(2.0));
  }
  return spreads.empty() ? 0 : median(spreads);
}

namespace {

// x = (I + lambda D'D)^-1 y for every joint's track at once, D the third-difference
// operator: a banded Cholesky factor (bandwidth 3), then the two triangular solves.
void whittaker(const std::vector<Vec3>& in, int frames, int joints, double lambda, std::vector<Vec3>& out) {
  const auto n = static_cast<std::size_t>(frames);
  constexpr double d[4] = {-1, 3, -3, 1};
  // band[i][m] = A(i, i - m), m = 0..3.
  std::vector<std::array<double, 4>> band(n, {0, 0, 0, 0});
  for (std::size_t r = 0; r + 3 < n; ++r)
    for (std::size_t a = 0; a < 4; ++a)
      for (std::size_t b = 0; b <= a; ++b) band[r + a][a - b] += lambda * d[a] * d[b];
  for (std::size_t i = 0; i < n; ++i) band[i][0] += 1;
  std::vector<std::array<double, 4>> L(n, {0, 0, 0, 0});
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t m = std::min<std::size_t>(3, i) + 1; m-- > 0;) {
      const std::size_t j = i - m;
      double sum = band[i][m];
      for (std::size_t k = (i >= 3 ? i - 3 : 0); k < j; ++k) sum -= L[i][i - k] * L[j][j - k];
      L[i][m] = m == 0 ? std::sqrt(sum) : sum / L[j][0];
    }
  const auto J = static_cast<std::size_t>(joints);
  out.resize(in.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < J; ++j) {
      Vec3 sum = in[i * J + j];
      for (std::size_t m = 1; m <= std::min<std::size_t>(3, i); ++m) sum -= L[i][m] * out[(i - m) * J + j];
      out[i * J + j] = sum / L[i][0];
    }
  for (std::size_t i = n; i-- > 0;)
    for (std::size_t j = 0; j < J; ++j) {
      Vec3 sum = out[i * J + j];
      for (std::size_t m = 1; m <= 3 && i + m < n; ++m) sum -= L[i + m][m] * out[(i + m) * J + j];
      out[i * J + j] = sum / L[i][0];
    }
}

}  // namespace

double smooth_positions(std::vector<Vec3>& positions, int frames, int joints, double noise) {
  if (!(noise > 0) || frames < 8 || joints < 1 || positions.size() != static_cast<std::size_t>(frames) * static_cast<std::size_t>(joints))
    return 0;
  // The strength is found on at most 4,000 frames (the residual is a property of the
  // smoother, not of the clip's length), by bisection in log space.
  const int probe_frames = std::min(frames, 4000);
  const std::vector<Vec3> probe(positions.begin(), positions.begin() + static_cast<std::ptrdiff_t>(probe_frames) * joints);
  std::vector<Vec3> smoothed;
  auto residual = [&](double lambda) {
    whittaker(probe, probe_frames, joints, lambda, smoothed);
    double sum = 0;
    for (std::size_t i = 0; i < probe.size(); ++i) sum += (smoothed[i] - probe[i]).squaredNorm();
    return std::sqrt(sum / (3.0 * static_cast<double>(probe.size())));
  };
  double low = -4, high = 8;
  for (int step = 0; step < 40; ++step) {
    const double middle = 0.5 * (low + high);
    (residual(std::pow(10.0, middle)) < noise ? low : high) = middle;
  }
  const double lambda = std::pow(10.0, 0.5 * (low + high));
  whittaker(positions, frames, joints, lambda, smoothed);
  positions.swap(smoothed);
  return lambda;
}

}  // namespace mtk
