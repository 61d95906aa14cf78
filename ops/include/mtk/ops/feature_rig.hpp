#pragma once
// mtk's 19-joint feature rig (the paper's): what the retarget presets map onto and what the
// VRNN's features are computed on. Defined here once.

#include <array>

namespace mtk::feature_rig {

constexpr int joint_count = 19;
enum Joint : int {
  hips,
  left_up_leg,
  left_leg,
  left_foot,
  left_toe,
  right_up_leg,
  right_leg,
  right_foot,
  right_toe,
  spine,
  spine1,
  neck1,
  head,
  left_arm,
  left_fore_arm,
  left_hand,
  right_arm,
  right_fore_arm,
  right_hand
};
// "Hips", "LeftUpLeg", ... in Joint order.
extern const std::array<const char*, joint_count> names;
// Parent of each joint, -1 for the hips.
extern const std::array<int, joint_count> parents;

}  // namespace mtk::feature_rig
