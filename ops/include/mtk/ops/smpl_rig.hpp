#pragma once
// The SMPL family's joints (SMPL, SMPL-H, SMPL-X), named as mtk's importers name them and in
// the models' own order, with their parents. Defined once for what reads and writes SMPL
// data: the positions importer's layouts, AMASS in and out, the HumanML3D features.

#include <string>
#include <vector>

namespace mtk::smpl {

// SMPL's first 22 joints (the body; HumanML3D's), then its two hands (24); SMPL-H's 52
// (the body's 22, then 15 per hand: index, middle, pinky, ring, thumb, three each, left
// first); SMPL-X's 55 (the body's 22, jaw, two eyes, then SMPL-H's hands). Empty for
// another count.
std::vector<std::string> joint_names(std::size_t count);
// The parent of each joint of joint_names(count), -1 for the pelvis.
std::vector<int> parents(std::size_t count);

// A joint name as SMPL's own files spell it ("L_Hip", "m_avg_L_Hip", "Left_Hip") brought
// to mtk's ("left_hip").
std::string canonical_name(const std::string& name);

}  // namespace mtk::smpl
