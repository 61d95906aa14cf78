#pragma once
// Root motion, as game engines take it: the root's path over the ground and its heading
// carried by a new top joint, the rest of the body moving in place below it, and back.

#include <mtk/clip.hpp>

#include <string>

namespace mtk {

struct RootMotionSettings {
  // Name of the new top joint; empty: "root", or "root_motion" when a joint is already
  // called root (CMU's ASF root is).
  std::string joint_name;
  // The top joint turns with the body's heading (the root's rotation about the up axis)
  // when true; when false it only translates and the old root keeps every rotation.
  bool heading = true;
};

// A new top joint above the clip's root: its translation is the root's position projected
// onto the ground (the up component removed, per metadata.up), its rotation (one channel
// about the up axis) the heading. The old root keeps its height and the rest of its motion,
// relative to that joint. World positions of every old joint are unchanged.
// Throws Error(usage) for a clip with several roots or a name already taken.
Clip split_root_motion(Clip clip, const RootMotionSettings& settings = {});

// The inverse: the top joint folded into its only child, which becomes the root again with
// the combined rotation and translation. split_root_motion then merge_root_motion gives back
// the clip (names, hierarchy, channels; motion to rounding). Throws Error(usage) when the
// top joint has other than one child, or the clip several roots.
Clip merge_root_motion(Clip clip);

// The heading of a top joint's rotation: its angle about `up`, in radians, the swing that
// leaves taken out. `previous` picks among the angles 2 pi apart (curves stay continuous)
// and is kept when the rotation has no defined heading (upside down about a level axis).
double heading_angle(const Quat& rotation, const Vec3& up, double previous);

}  // namespace mtk
