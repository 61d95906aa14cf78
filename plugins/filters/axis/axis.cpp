// axis:up=y|z - convert between Z-up and Y-up (a change of basis: channel values keep).
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class AxisFilter final : public Filter {
 public:
  AxisFilter()
      : Filter(PluginInfo{"axis",
                          "convert between Z-up and Y-up (right-handed; Z-up to Y-up turns -90 degrees about X)",
                          {},
                          {{"up", OptionType::choice, "y", "up axis wanted", {"y", "z"}}},
                          true,
                          {"markers"}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    return to_up_axis(std::move(clip), context.options.get("up") == "z" ? UpAxis::z : UpAxis::y);
  }
};

}  // namespace

MTK_PLUGIN(axis, "1.0.0") { registry.add(std::make_shared<AxisFilter>()); }
