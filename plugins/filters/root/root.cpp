// root:origin=first,facing=+z - start at the origin, facing a chosen direction.
#include <mtk/clip_ops.hpp>
#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>

#include <cmath>

namespace {

using namespace mtk;

class RootFilter final : public Filter {
 public:
  RootFilter()
      : Filter(PluginInfo{"root",
                          "move the clip so its root starts above the origin (height kept) and the body faces a direction "
                          "(from its left/right joints at frame 0)",
                          {},
                          {{"origin", OptionType::choice, "first", "first: root's first frame above the origin; keep", {"first", "keep"}},
                           {"facing",
                            OptionType::choice,
                            "+z",
                            "direction the body faces at frame 0, or keep",
                            {"+z", "-z", "+x", "-x", "+y", "-y", "keep"}}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    if (clip.motion.frame_count() == 0) return clip;
    const UpAxis up_axis = clip.metadata.up;
    const Vec3 up = up_axis == UpAxis::y ? Vec3::UnitY() : Vec3::UnitZ();
    const std::string facing = context.options.get("facing");
    Mat3 turn = Mat3::Identity();
    if (facing != "keep") {
      const int axis = facing[1] - 'x';
      if ((up_axis == UpAxis::y && axis == 1) || (up_axis == UpAxis::z && axis == 2))
        throw Error(ErrorCode::usage, "root facing=" + facing + " is the up axis");
      Vec3 wanted = Vec3::Zero();
      wanted[axis] = facing[0] == '-' ? -1 : 1;
      // Facing = left x up, left from the mirrored joint pairs (hips, shoulders, ...).
      const MirrorPairs pairs = mirror_pairs(clip.skeleton);
      std::vector<Vec3> p = world_positions(clip.skeleton, clip.motion, 0, 1);
      Vec3 left = Vec3::Zero();
      for (int j = 0; j < clip.skeleton.size(); ++j)
        if (pairs.side[static_cast<std::size_t>(j)] > 0)
          left += p[static_cast<std::size_t>(j)] - p[static_cast<std::size_t>(pairs.partner[static_cast<std::size_t>(j)])];
      left -= left.dot(up) * up;
      if (left.norm() < 1e-9)
        throw Error(ErrorCode::unsupported, "root facing: no left/right joint pairs to tell which way the body faces (use facing=keep)");
      Vec3 forward = left.normalized().cross(up);
      double angle = std::atan2(forward.cross(wanted).dot(up), forward.dot(wanted));
      turn = Eigen::AngleAxisd(angle, up).toRotationMatrix();
    }
    Motion& m = clip.motion;
    for (int j = 0; j < clip.skeleton.size(); ++j) {
      if (clip.skeleton[j].parent >= 0) continue;
      const Quat q_turn(turn);
      int track = m.track_of(j);
      for (int f = 0; f < m.frame_count(); ++f) {
        m.rotation(f, j) = (q_turn * m.rotation(f, j)).normalized();
        if (track >= 0) m.translation(f, track) = turn * m.translation(f, track);
      }
      if (track < 0) clip.skeleton[j].offset = turn * clip.skeleton[j].offset;
    }
    if (context.options.get("origin") == "first") {
      Vec3 start = world_positions(clip.skeleton, clip.motion, 0, 1)[0];
      Vec3 shift = -(start - start.dot(up) * up);
      for (int j = 0; j < clip.skeleton.size(); ++j) {
        if (clip.skeleton[j].parent >= 0) continue;
        int track = m.track_of(j);
        if (track < 0)
          clip.skeleton[j].offset += shift;
        else
          for (int f = 0; f < m.frame_count(); ++f) m.translation(f, track) += shift;
      }
    }
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(root, "1.0.0") { registry.add(std::make_shared<RootFilter>()); }
