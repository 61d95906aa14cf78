#include "rig.hpp"

#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>

#include <cmath>

namespace mtk::vrnn {

const std::array<const char*, rig_joints> rig_names = {
    "Hips",     "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg",  "RightLeg",  "RightFoot", "RightToeBase", "Spine",
    "Spine1",   "Neck1",     "Head",    "LeftArm",  "LeftForeArm", "LeftHand",    "RightArm",  "RightForeArm", "RightHand"};
const std::array<int, rig_joints> rig_parents = {-1, hips, left_up_leg, left_leg, left_foot, hips, right_up_leg, right_leg, right_foot,
                                                 hips, spine, spine1, neck1, spine1, left_arm, left_fore_arm, spine1, right_arm, right_fore_arm};

RigMotion to_rig(const Registry& registry, Clip clip, const std::string& map, Diagnostics& diagnostics) {
  const std::string what = clip.metadata.source_path;
  clip = registry.apply(registry.filter("retarget"), std::move(clip), {{"map", map}}, diagnostics);
  if (std::abs(clip.motion.frame_rate - feature_fps) > 1e-9)
    clip = registry.apply(registry.filter("resample"), std::move(clip), {{"fps", "30"}}, diagnostics);
  clip = registry.apply(registry.filter("units"), std::move(clip), {{"to", "m"}}, diagnostics);
  clip = registry.apply(registry.filter("axis"), std::move(clip), {{"up", "y"}}, diagnostics);

  std::array<int, rig_joints> index{};
  std::string missing;
  for (int j = 0; j < rig_joints; ++j) {
    index[static_cast<std::size_t>(j)] = clip.skeleton.find(rig_names[static_cast<std::size_t>(j)]);
    if (index[static_cast<std::size_t>(j)] < 0) missing += (missing.empty() ? "" : ", ") + std::string(rig_names[static_cast<std::size_t>(j)]);
  }
  if (!missing.empty())
    throw Error(ErrorCode::bad_input, "the joint map leaves rig joints unmapped: " + missing + " (map " + map + ")", SourceLocation{what, 0, 0});
  std::vector<Vec3> world = world_positions(clip);
  const int frames = clip.motion.frame_count(), joints = clip.skeleton.size();
  RigMotion out;
  out.source = what;
  out.positions.resize(static_cast<std::size_t>(frames) * rig_joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < rig_joints; ++j) {
      const Vec3& p = world[static_cast<std::size_t>(f) * static_cast<std::size_t>(joints) + static_cast<std::size_t>(index[static_cast<std::size_t>(j)])];
      if (!p.allFinite()) throw Error(ErrorCode::bad_input, "non-finite joint position at frame " + std::to_string(f), SourceLocation{what, 0, 0});
      out.positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)] = p;
    }
  return out;
}

}  // namespace mtk::vrnn
