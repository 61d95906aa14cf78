#pragma once
// The paper's per-frame features (section 3), and their inverse.
//
// Body frame at frame t, from the world positions p_j (metres, Y up):
//   v_l = p_LeftArm - p_Hips, v_r = p_RightArm - p_Hips, v_f = v_l x v_r (forward),
//   e_y = (0, 1, 0), e_x = normalize(v_f x e_y), e_z = e_y x e_x,
//   origin o = the hips projected onto the floor (the lowest rig joint of frame 0).
// With e_x pointing to the body's right and e_z forward, R = [e_x e_y e_z] is a reflection
// (det -1): the frame is left-handed, as the paper defines it. M_gl = [R o; 0 1] maps body
// coordinates to world ones and M_lg = [R^T  -R^T o; 0 1] is its exact inverse.
//
// Frame vector (58): hips height above the floor; the 18 other joints in the body frame
// (rig order); and from dM(t) = M_lg(t-1) M_gl(t), the body's displacement in x and z of
// frame t-1 (metres per frame) and its yaw about y (radians per frame; dR = Ry(yaw)).
// Frame 0 has zero velocities.

#include "rig.hpp"

#include <string>
#include <vector>

namespace mtk::vrnn {

constexpr int feature_dims = 1 + 3 * (rig_joints - 1) + 3;
constexpr int feature_vx = feature_dims - 3, feature_vz = feature_dims - 2, feature_wy = feature_dims - 1;

// World = rotation * body + origin.
struct BodyFrame {
  Mat3 rotation = Mat3::Identity();
  Vec3 origin = Vec3::Zero();
};

// Column names: root_y, LeftUpLeg.x, ..., RightHand.z, root_vx, root_vz, root_wy.
std::vector<std::string> feature_names();

// The floor of a clip as the features define it: its lowest joint at its first frame
// (`first_pose`: 19 positions).
double floor_height(const Vec3* first_pose);

// The body frame of one pose (19 positions); `previous_x` is used when the shoulders
// give no horizontal forward direction.
BodyFrame body_frame(const Vec3* pose, double floor, const Vec3& previous_x);

// The frame facing +Z at the world origin, floor at y = 0: where generated motion starts.
BodyFrame start_frame();

// The next frame's body frame from this one and the displacement dx, dz (body axes, metres
// per frame) and yaw rate wy (radians per frame): M_gl(t) = M_gl(t-1) dM(t).
void advance(BodyFrame& frame, double dx, double dz, double wy);

// frames x 58, row-major.
std::vector<double> compute_features(const RigMotion& motion);
// The body frames compute_features used, one per frame.
std::vector<BodyFrame> body_frames(const RigMotion& motion);

// Rebuilds world positions (frames x 19) from `frames` feature rows, the first placed at
// `first` (its velocities unused); later frames integrate the root velocity and yaw rate.
std::vector<Vec3> positions_from_features(const double* features, int frames, const BodyFrame& first);

}  // namespace mtk::vrnn
