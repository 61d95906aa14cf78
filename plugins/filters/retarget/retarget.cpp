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
#include <mtk/plugin/input.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class Retarget final : public Filter {
 public:
  Retarget()
      : Filter(PluginInfo{
            "retarget",
            "select and rename joints to a target set (presets: the 19-joint feature rig), or move the motion onto a character "
            "(to=FILE: any file an importer reads)",
            {},
            {{"map", OptionType::string, "auto",
              "a map file (Target Source per line) or a preset: " + retarget_preset_names() +
                  "; auto picks the preset that fits. With to=: how the source maps onto the feature rig"},
             {"exact", OptionType::boolean, "true", "keep world positions exactly (translation tracks where dropped joints move)"},
             {"to", OptionType::path, "",
              "a character (BVH, glTF/GLB, FBX, ASF, ...): the output takes its skeleton exactly and the source's motion"},
             {"to_map", OptionType::string, "auto", "with to=: how the character maps onto the feature rig (a preset or a map file)"},
             {"scale_root", OptionType::boolean, "true", "with to=: scale the hips' path by the ratio of leg lengths"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    const Options& o = context.options;
    if (!o.has("to")) return retarget(clip, joint_map(clip.skeleton, o.get("map")), o.get_bool("exact"));
    if (!context.registry) throw Error(ErrorCode::usage, "retarget to=: needs a registry to read the character");
    const std::string file = o.get("to");
    Clip character = read_input(*context.registry, InputSpec{{file}}, file, context.diagnostics);
    CharacterReport report;
    const Clip out =
        retarget_to_character(clip, character, CharacterSettings{o.get("map"), o.get("to_map"), o.get_bool("scale_root"), file}, &report);
    auto list = [](const std::vector<std::string>& names) {
      std::string text;
      for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
      return text.empty() ? std::string("none") : text;
    };
    context.diagnostics.note("retarget onto " + file + ": " + std::to_string(report.pairs.size()) + " bones mapped, hips path scaled by " +
                             number_text(report.root_scale) + "; kept at rest: " + list(report.unmapped_target) +
                             "; source joints dropped: " + list(report.dropped_source));
    return out;
  }
};

}  // namespace

MTK_PLUGIN(retarget, "1.0.0") { registry.add(std::make_shared<Retarget>()); }
