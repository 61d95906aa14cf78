// retarget:map=FILE|PRESET - select and rename joints to a target joint set.
//
// The presets bring the common skeletons to mtk's 19-joint feature rig (the VRNN rig):
// Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, RightUpLeg, RightLeg, RightFoot,
// RightToeBase, Spine, Spine1, Neck1, Head, LeftArm, LeftForeArm, LeftHand, RightArm,
// RightForeArm, RightHand. A map file holds "Target Source" lines (# comments); a source
// "joint@end" is that joint's End Site. The output keeps world positions exactly: a joint
// whose dropped ancestors move it off its rest offset gets a translation track
// (exact=false keeps rest offsets instead).
#include <mtk/ops/retarget.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class Retarget final : public Filter {
 public:
  Retarget()
      : Filter(PluginInfo{
            "retarget",
            "select and rename joints to a target set (presets: the 19-joint feature rig)",
            {},
            {{"map", OptionType::string, "auto",
              "a map file (Target Source per line) or a preset: " + retarget_preset_names() + "; auto picks the preset that fits"},
             {"exact", OptionType::boolean, "true", "keep world positions exactly (translation tracks where dropped joints move)"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    return retarget(clip, joint_map(clip.skeleton, context.options.get("map")), context.options.get_bool("exact"));
  }
};

}  // namespace

MTK_PLUGIN(retarget, "1.0.0") { registry.add(std::make_shared<Retarget>()); }
