#pragma once
// Forward kinematics: local rotations and translations to world transforms.
// world_rotation(j) = world_rotation(parent) * local_rotation(j)
// world_position(j) = world_position(parent) + world_rotation(parent) * local_translation(j)

#include <mtk/clip.hpp>

#include <limits>
#include <span>
#include <string>
#include <vector>

namespace mtk {

// Local translation of a joint: its animated track if it has one, else its rest offset.
Vec3 local_translation(const Skeleton& skeleton, const Motion& motion, int frame, int joint);

// World rotations and positions of every joint at one frame (spans sized to the skeleton).
void world_pose(const Skeleton& skeleton, const Motion& motion, int frame, std::span<Quat> rotations, std::span<Vec3> positions);

// World positions for frames [begin, end): row-major, (end - begin) x joints.
std::vector<Vec3> world_positions(const Skeleton& skeleton, const Motion& motion, int begin, int end);
inline std::vector<Vec3> world_positions(const Clip& clip) {
  return world_positions(clip.skeleton, clip.motion, 0, clip.motion.frame_count());
}

// World positions of every end site for frames [begin, end): (end - begin) x (joints with an end site).
std::vector<Vec3> world_end_sites(const Skeleton& skeleton, const Motion& motion, int begin, int end);

// Joint (and end-site) positions of the rest pose, all local rotations identity.
std::vector<Vec3> rest_positions(const Skeleton& skeleton);

struct Bounds {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool empty() const { return !(min.x() <= max.x()); }
  Vec3 size() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
};

// Bounding box of all joint positions and seen markers over all frames.
Bounds world_bounds(const Clip& clip);

// Height of the rest pose along the up axis, joints and end sites included; the
// bounding-box diagonal when that is zero. The yardstick for relative tolerances.
double rest_height(const Skeleton& skeleton, UpAxis up);

// The height of a human skeleton standing, for guessing units: the larger of the rest
// height and the median height (vertical extent) of up to 15 frames spread over the clip,
// since some rest poses lie along an axis (Bandai Namco's lie along +X) and a clip may
// start crouched.
double standing_height(const Clip& clip);

// Worst world-space distance between joints of the same name in two clips, frame by
// frame (ACL-style comparison). Joints present in only one clip are ignored; both clips
// must have the same number of frames.
struct WorldError {
  double max = 0.0;
  double mean = 0.0;
  int frame = -1;  // where the maximum occurs
  std::string joint;
  int compared_joints = 0;
};
WorldError world_position_error(const Clip& a, const Clip& b);

}  // namespace mtk
