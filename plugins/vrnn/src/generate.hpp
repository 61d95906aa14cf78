#pragma once
// Generation: sample the learned prior, decode, feed back; then world positions, an
// optional zero-phase low-pass (the jitter remedy), and a full clip on the rig skeleton.

#include "model_file.hpp"

#include <mtk/clip.hpp>

namespace mtk::vrnn {

// De-standardized features of `count` sequences of `frames`: count x (frames*58).
Eigen::MatrixXd generate_features(const Model& model, int count, int frames, std::uint64_t seed);

// Zero-phase Butterworth (order 2) on every coordinate of world positions (frames x 19),
// cutoff in Hz at 30 fps; 0 leaves them as they are.
void smooth_positions(std::vector<Vec3>& positions, int frames, double cutoff_hz);

// The rig skeleton of a model: its rest offsets, BVH-style channels (root XYZ position and
// ZYX rotation, ZYX rotation elsewhere), short end sites on the leaves.
Skeleton rig_skeleton(const Model& model);

struct PoseFit {
  Clip clip;
  double mean_error = 0;  // metres, over all joints and frames
  double max_error = 0;
};
// Rotations that point every bone at its generated child. Joints with several children
// (hips, chest) take the best rotation of all their child offsets (Kabsch), which fixes
// their twist by the hip and shoulder lines; single-child joints take the smallest
// rotation from their parent's orientation (no twist of their own); leaves follow
// their parent. The root moves with the generated hips.
PoseFit fit_pose(const Model& model, const std::vector<Vec3>& positions, int frames);

}  // namespace mtk::vrnn
