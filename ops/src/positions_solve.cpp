#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/math.hpp>
#include <mtk/ops/positions_solve.hpp>

#include <algorithm>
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
  clip.motion = Motion(frames, joints, fps, {0});
  std::vector<Quat> world(static_cast<std::size_t>(joints));
  std::vector<Vec3> from, to;
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < joints; ++j) {
      const auto& kids = children[static_cast<std::size_t>(j)];
      const int parent = layout.parents[static_cast<std::size_t>(j)];
      const Quat parent_world = parent < 0 ? Quat::Identity() : world[static_cast<std::size_t>(parent)];
      Quat w = parent_world;
      if (kids.size() > 1) {
        from.clear(), to.clear();
        for (int c : kids) from.push_back(clip.skeleton[c].offset), to.push_back(at(f, c) - at(f, j));
        w = best_rotation(from, to);
      } else if (kids.size() == 1) {
        const Vec3 a = parent_world * clip.skeleton[kids[0]].offset, b = at(f, kids[0]) - at(f, j);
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

}  // namespace mtk
