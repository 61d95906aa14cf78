#pragma once
// Rotation features: what mtk's own models learn instead of the paper's positions, so a
// decoded pose is the rig skeleton posed by forward kinematics and keeps its bone lengths
// by construction (no pose fit after generation).
//
// Frame vector (88): hips height above the floor, the body's displacement in x and z and
// its yaw rate (the paper's trajectory, see features.hpp), then the 6-D rotation of each
// posed joint (Zhou et al. 2019: the first two columns of the rotation matrix, which
// Gram-Schmidt maps back to a rotation continuously): the hips relative to the heading
// frame [left, up, forward] of the body frame, every other joint relative to its parent.
// Only the 14 joints that have a child in the rig are posed; the leaves (toes, head,
// hands) have no bone below them.
//
// Real clips are brought to these features by fitting the rig to their joint positions
// (fit_pose: every bone pointed at its child, twist fixed by the hip and shoulder lines).

#include "features.hpp"

#include <mtk/clip.hpp>

#include <array>
#include <string>
#include <vector>

namespace mtk::vrnn {

using RestOffsets = std::array<Vec3, rig_joints>;

constexpr std::array<int, 14> posed_joints = {hips,  left_up_leg, left_leg, left_foot, right_up_leg,  right_leg, right_foot,
                                              spine, spine1,      neck1,    left_arm,  left_fore_arm, right_arm, right_fore_arm};
constexpr int rotation_dims = 4 + 6 * static_cast<int>(posed_joints.size());
constexpr int rotation_root_y = 0, rotation_vx = 1, rotation_vz = 2, rotation_wy = 3;

enum class FeatureKind { positions, rotations };
// Frame vector length: the kind's features, and with `contacts` the two contact columns.
int feature_count(FeatureKind kind, bool contacts = false);
std::string feature_kind_name(FeatureKind kind);
std::vector<std::string> feature_names(FeatureKind kind, bool contacts = false);

// Contact columns, appended to a frame vector when the model learns contacts: 1 where the
// left (then the right) foot stands on the ground, else 0, as the contacts filter labels
// the real clip (its ankle or its toe in contact). Generation reads them back to know
// which feet to plant, instead of guessing from where its feet happen to be.
constexpr int contact_columns = 2;
// frames x 2 labels of world positions on the rig (frames x 19, metres, Y up, 30 fps).
std::vector<double> foot_contact_labels(const std::vector<Vec3>& positions);
// `rows` (frames x dims) with each frame's two labels appended: frames x (dims + 2).
std::vector<double> with_contact_columns(const std::vector<double>& rows, int dims, const std::vector<Vec3>& positions);

// The first two columns of `m`, and back (Gram-Schmidt; a degenerate pair gives identity).
void to_six_d(const Mat3& m, double* out);
Mat3 from_six_d(const double* six);

// The rig skeleton: the rest offsets, BVH-style channels (root XYZ position and ZYX
// rotation, ZYX rotation elsewhere), short end sites on the leaves.
Skeleton rig_skeleton(const RestOffsets& rest);

struct PoseFit {
  Clip clip;
  double mean_error = 0;  // metres, over all joints and frames
  double max_error = 0;
};
// Rotations that point every bone at its child's position. Joints with several children
// (hips, chest) take the best rotation of all their child offsets (Kabsch), which fixes
// their twist by the hip and shoulder lines; single-child joints take the smallest
// rotation from their parent's orientation (no twist of their own); leaves follow
// their parent. The root moves with the hips.
PoseFit fit_pose(const RestOffsets& rest, const std::vector<Vec3>& positions, int frames);

// frames x 88 of a real clip on the rig.
std::vector<double> rotation_features(const RigMotion& motion, const RestOffsets& rest);

// The clip on the rig skeleton that `frames` rows of rotation features describe, the first
// frame placed at `first` (its velocities unused), later ones integrating the trajectory.
// `stride`: the length of a row (more than rotation_dims when contact columns follow).
Clip clip_from_rotation_features(const double* features, int frames, const RestOffsets& rest, const BodyFrame& first,
                                 int stride = rotation_dims);

}  // namespace mtk::vrnn
