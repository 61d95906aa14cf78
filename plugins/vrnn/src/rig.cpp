#include "rig.hpp"

#include <mtk/fk.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/ops/resample.hpp>
#include <mtk/ops/retarget.hpp>

#include <cmath>

namespace mtk::vrnn {

Clip rig_clip(Clip clip, const std::string& map) {
  const std::string what = clip.metadata.source_path;
  try {
    clip = retarget(clip, joint_map(clip, map));
    if (std::abs(clip.motion.frame_rate - feature_fps) > 1e-9) clip = resample(std::move(clip), feature_fps);
    return to_up_axis(to_metres(std::move(clip)), UpAxis::y);
  } catch (const Error& e) {
    throw e.with_file(what);
  }
}

namespace {

RigMotion positions_of(const Clip& clip, const std::string& what, const std::string& map) {
  std::array<int, rig_joints> index{};
  std::string missing;
  for (int j = 0; j < rig_joints; ++j) {
    index[static_cast<std::size_t>(j)] = clip.skeleton.find(rig_names[static_cast<std::size_t>(j)]);
    if (index[static_cast<std::size_t>(j)] < 0)
      missing += (missing.empty() ? "" : ", ") + std::string(rig_names[static_cast<std::size_t>(j)]);
  }
  if (!missing.empty())
    throw Error(ErrorCode::bad_input, "the joint map leaves rig joints unmapped: " + missing + " (map " + map + ")",
                SourceLocation{what, 0, 0});
  std::vector<Vec3> world = world_positions(clip);
  const int frames = clip.motion.frame_count(), joints = clip.skeleton.size();
  RigMotion out;
  out.source = what;
  out.positions.resize(static_cast<std::size_t>(frames) * rig_joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < rig_joints; ++j) {
      const Vec3& p = world[static_cast<std::size_t>(f) * static_cast<std::size_t>(joints) +
                            static_cast<std::size_t>(index[static_cast<std::size_t>(j)])];
      if (!p.allFinite())
        throw Error(ErrorCode::bad_input, "non-finite joint position at frame " + std::to_string(f), SourceLocation{what, 0, 0});
      out.positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)] = p;
    }
  return out;
}

}  // namespace

RigMotion to_rig(Clip clip, const std::string& map) {
  const std::string what = clip.metadata.source_path;
  return positions_of(rig_clip(std::move(clip), map), what, map);
}

RigMotion rig_positions(const Clip& clip, const std::string& what) { return positions_of(clip, what, "none"); }

}  // namespace mtk::vrnn
