#pragma once
// The 19-joint feature rig of the paper, and bringing any clip onto it: retarget (a
// preset or map file), 30 fps, metres, Y up (the shared motion operations), then world
// positions.

#include <mtk/clip.hpp>
#include <mtk/error.hpp>
#include <mtk/io.hpp>
#include <mtk/ops/feature_rig.hpp>

#include <array>
#include <string>
#include <vector>

namespace mtk::vrnn {

// The rig is mtk's feature rig, defined once beside the retarget presets that map onto it.
constexpr int rig_joints = feature_rig::joint_count;
using RigJoint = feature_rig::Joint;
using enum feature_rig::Joint;
inline const auto& rig_names = feature_rig::names;
inline const auto& rig_parents = feature_rig::parents;  // -1 for the hips
// The joints a foot stands on: grounding, contacts and skating all look at these.
constexpr std::array<int, 4> foot_joints = {left_foot, left_toe, right_foot, right_toe};

constexpr double feature_fps = 30.0;

// World positions in metres, Y up, at 30 fps: frame-major, frames x 19.
struct RigMotion {
  std::string source;
  std::vector<Vec3> positions;
  int frames() const { return static_cast<int>(positions.size() / rig_joints); }
  const Vec3& at(int frame, int joint) const {
    return positions[static_cast<std::size_t>(frame) * rig_joints + static_cast<std::size_t>(joint)];
  }
};

// `map`: "auto", a retarget preset name or a map file. Throws Error naming the file and the
// unmapped joints when the map does not fit; non-finite positions are an error too.
RigMotion to_rig(Clip clip, const std::string& map);
// The clip as `mtk convert --filter retarget:map=MAP --filter resample:fps=30 --filter
// units:to=m` leaves it (Y up): what to_rig reads its positions from.
Clip rig_clip(Clip clip, const std::string& map);
// The rig joints' world positions of a clip whose joints carry the rig's names (a rig_clip,
// a generated clip, either read back from a file); `what` names it in errors.
RigMotion rig_positions(const Clip& clip, const std::string& what);

}  // namespace mtk::vrnn
