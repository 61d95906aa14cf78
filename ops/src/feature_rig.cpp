#include <mtk/ops/feature_rig.hpp>

namespace mtk::feature_rig {

const std::array<const char*, joint_count> names = {
    "Hips",   "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot",    "RightToeBase", "Spine",
    "Spine1", "Neck1",     "Head",    "LeftArm",  "LeftForeArm", "LeftHand",   "RightArm", "RightForeArm", "RightHand"};
const std::array<int, joint_count> parents = {-1,        hips,          left_up_leg, left_leg,  left_foot,     hips,  right_up_leg,
                                              right_leg, right_foot,    hips,        spine,     spine1,        neck1, spine1,
                                              left_arm,  left_fore_arm, spine1,      right_arm, right_fore_arm};

}  // namespace mtk::feature_rig
