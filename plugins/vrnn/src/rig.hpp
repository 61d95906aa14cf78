#pragma once
// The 19-joint feature rig of the paper, and bringing any clip onto it: retarget (a
// preset or map file), 30 fps, metres, Y up, then world positions.

#include <mtk/clip.hpp>
#include <mtk/error.hpp>
#include <mtk/io.hpp>

#include <array>
#include <string>
#include <vector>

namespace mtk {
class Registry;
}

namespace mtk::vrnn {

constexpr int rig_joints = 19;
enum RigJoint : int {
  hips, left_up_leg, left_leg, left_foot, left_toe, right_up_leg, right_leg, right_foot, right_toe,
  spine, spine1, neck1, head, left_arm, left_fore_arm, left_hand, right_arm, right_fore_arm, right_hand
};
extern const std::array<const char*, rig_joints> rig_names;
extern const std::array<int, rig_joints> rig_parents;  // -1 for the hips
// The joints a foot stands on: grounding, contacts and skating all look at these.
constexpr std::array<int, 4> foot_joints = {left_foot, left_toe, right_foot, right_toe};

constexpr double feature_fps = 30.0;

// World positions in metres, Y up, at 30 fps: frame-major, frames x 19.
struct RigMotion {
  std::string source;
  std::vector<Vec3> positions;
  int frames() const { return static_cast<int>(positions.size() / rig_joints); }
  const Vec3& at(int frame, int joint) const { return positions[static_cast<std::size_t>(frame) * rig_joints + static_cast<std::size_t>(joint)]; }
};

// `map`: "auto", a retarget preset name or a map file. Throws Error naming the file and the
// unmapped joints when the map does not fit; non-finite positions are an error too.
RigMotion to_rig(const Registry& registry, Clip clip, const std::string& map, Diagnostics& diagnostics);

}  // namespace mtk::vrnn
