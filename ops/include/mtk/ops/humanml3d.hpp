#pragma once
// The HumanML3D motion representation (Guo et al., "Generating Diverse and Natural 3D Human
// Motions from Text", CVPR 2022): 263 numbers per frame that text-to-motion models and their
// standard evaluators read. Computed as the dataset's own motion_representation code does
// (EricGuo5513/HumanML3D, process_file), step for step:
//   1. bones rescaled to the dataset's target skeleton along their observed directions, the
//      root scaled by the ratio of the leg lengths (uniform_skeleton);
//   2. the lowest point of the clip put on the floor, the first root at the XZ origin, the
//      first frame turned to face +Z (from the hips and shoulders);
//   3. per frame: the root's angular velocity about Y, its XZ velocity and height (4); the
//      21 joints' positions relative to the root, facing +Z (63); their rotations as the
//      first two columns of the rotation matrix (126), from the dataset's inverse kinematics
//      with the facing direction smoothed by a Gaussian of 20 frames; all 22 joints'
//      velocities in the root's frame (66); foot contacts of both feet (4).
// There is one row fewer than frames (velocities need the next frame).

#include <mtk/math.hpp>

#include <vector>

namespace mtk::humanml3d {

constexpr int joint_count = 22;  // SMPL's first 22, in SMPL's order
constexpr int feature_count = 263;
constexpr double frame_rate = 20;  // what the dataset and its evaluators assume

// `positions`: frames x 22 joints (frame-major) in metres, Y up, 20 fps. Returns
// (frames - 1) x 263 values, row-major. Throws Error(usage) for fewer than 2 frames.
std::vector<double> features(const std::vector<Vec3>& positions, int frames);

}  // namespace mtk::humanml3d
