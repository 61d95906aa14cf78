// axis:up=y|z - convert between Z-up and Y-up (a change of basis: channel values keep).
#include <mtk/clip_ops.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class AxisFilter final : public Filter {
 public:
  AxisFilter()
      : Filter(PluginInfo{"axis", "convert between Z-up and Y-up (right-handed; Z-up to Y-up turns -90 degrees about X)", {},
                          {{"up", OptionType::choice, "y", "up axis wanted", {"y", "z"}}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    const UpAxis target = context.options.get("up") == "z" ? UpAxis::z : UpAxis::y;
    change_basis(clip, up_axis_conversion(clip.metadata.up, target));
    clip.metadata.up = target;
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(axis, "1.0.0") { registry.add(std::make_shared<AxisFilter>()); }
