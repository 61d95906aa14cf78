#include "channels.hpp"

#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/root_motion.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mtk {

namespace {

Vec3 up_vector(UpAxis up) { return up == UpAxis::y ? Vec3::UnitY() : Vec3::UnitZ(); }

// Parents precede children, so the one root is joint 0.
void require_one_root(const Skeleton& skeleton, const std::string& what) {
  std::string names;
  int roots = 0;
  for (const Joint& joint : skeleton.joints)
    if (joint.parent < 0) names += (roots++ ? ", " : "") + joint.name;
  if (roots != 1)
    throw Error(ErrorCode::usage,
                what + " needs a clip with one root joint; this one has " + std::to_string(roots) + (roots ? " (" + names + ")" : ""));
}

}  // namespace

double heading_angle(const Quat& rotation, const Vec3& up, double previous) {
  // The twist about `up` of rotation = twist * swing is the quaternion's projection onto
  // (w, up): its angle is the heading.
  const double along = rotation.vec().dot(up);
  if (std::hypot(rotation.w(), along) < 1e-6) return previous;
  const double angle = 2 * std::atan2(along, rotation.w());
  const double turn = 2 * std::numbers::pi;
  return angle + turn * std::round((previous - angle) / turn);
}

Clip split_root_motion(Clip clip, const RootMotionSettings& settings) {
  const Skeleton& old = clip.skeleton;
  const Motion& motion = clip.motion;
  require_one_root(old, "root-motion");
  std::string name = settings.joint_name;
  if (name.empty()) name = old.find("root") < 0 ? "root" : "root_motion";
  if (old.find(name) >= 0)
    throw Error(ErrorCode::usage, "root-motion: the clip already has a joint named '" + name + "'; give the new top joint another name");

  const Vec3 up = up_vector(clip.metadata.up);
  Skeleton skeleton;
  Joint top{name, -1, Vec3::Zero(), {Channel::tx, Channel::ty, Channel::tz}};
  if (settings.heading) top.channels.push_back(clip.metadata.up == UpAxis::y ? Channel::ry : Channel::rz);
  skeleton.joints.push_back(top);
  for (Joint joint : old.joints) {
    joint.parent += 1;  // the old root's -1 becomes the new top joint
    skeleton.joints.push_back(std::move(joint));
  }
  add_translation_channels(skeleton[1]);

  std::vector<int> translated{0, 1};
  std::vector<std::pair<int, int>> tracks;  // (old track, new track) of the joints below the root
  for (int joint : motion.translated_joints())
    if (joint != 0) translated.push_back(joint + 1);
  const int frames = motion.frame_count(), joints = old.size();
  Motion out(frames, joints + 1, motion.frame_rate, translated);
  for (int joint : motion.translated_joints())
    if (joint != 0) tracks.emplace_back(motion.track_of(joint), out.track_of(joint + 1));

  double heading = 0;
  for (int f = 0; f < frames; ++f) {
    const Quat& rotation = motion.rotation(f, 0);
    const Vec3 position = local_translation(old, motion, f, 0);
    const Vec3 ground = position - position.dot(up) * up;
    Quat turn = Quat::Identity();
    if (settings.heading) {
      heading = heading_angle(rotation, up, heading);
      turn = Quat(Eigen::AngleAxisd(heading, up));
    }
    out.rotation(f, 0) = turn;
    out.translation(f, 0) = ground;
    out.rotation(f, 1) = settings.heading ? (turn.conjugate() * rotation).normalized() : rotation;
    // The turn is about `up`, so what is left of the position (its height) needs none.
    out.translation(f, 1) = position - ground;
    std::copy(motion.frame_rotations(f).begin() + 1, motion.frame_rotations(f).end(), out.frame_rotations(f).begin() + 2);
    for (auto [from, to] : tracks) out.translation(f, to) = motion.translation(f, from);
  }
  clip.skeleton = std::move(skeleton);
  clip.motion = std::move(out);
  return clip;
}

Clip merge_root_motion(Clip clip) {
  const Skeleton& old = clip.skeleton;
  const Motion& motion = clip.motion;
  require_one_root(old, "root-motion mode=merge");
  const std::vector<int> children = old.children(0);
  if (children.size() != 1)
    throw Error(ErrorCode::usage, "root-motion mode=merge folds the top joint '" + old[0].name + "' into its only child; it has " +
                                      std::to_string(children.size()) + " children");
  if (old[0].end_site)
    throw Error(ErrorCode::usage, "root-motion mode=merge: the top joint '" + old[0].name + "' has an End Site, which merging would lose");
  // Every joint descends from the child, and parents precede children: the child is joint 1.
  Skeleton skeleton;
  for (int j = 1; j < old.size(); ++j) {
    Joint joint = old[j];
    joint.parent = j == 1 ? -1 : joint.parent - 1;
    skeleton.joints.push_back(std::move(joint));
  }
  add_translation_channels(skeleton[0]);

  std::vector<int> translated{0};
  for (int joint : motion.translated_joints())
    if (joint > 1) translated.push_back(joint - 1);
  const int frames = motion.frame_count(), joints = old.size();
  Motion out(frames, joints - 1, motion.frame_rate, translated);
  std::vector<std::pair<int, int>> tracks;
  for (int joint : motion.translated_joints())
    if (joint > 1) tracks.emplace_back(motion.track_of(joint), out.track_of(joint - 1));

  for (int f = 0; f < frames; ++f) {
    const Quat& top = motion.rotation(f, 0);
    out.rotation(f, 0) = (top * motion.rotation(f, 1)).normalized();
    out.translation(f, 0) = local_translation(old, motion, f, 0) + top * local_translation(old, motion, f, 1);
    std::copy(motion.frame_rotations(f).begin() + 2, motion.frame_rotations(f).end(), out.frame_rotations(f).begin() + 1);
    for (auto [from, to] : tracks) out.translation(f, to) = motion.translation(f, from);
  }
  clip.skeleton = std::move(skeleton);
  clip.motion = std::move(out);
  return clip;
}

}  // namespace mtk
