// scale:factor=F - make the performer bigger or smaller (lengths times F, unit unchanged).
#include <mtk/clip_ops.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class Scale final : public Filter {
 public:
  Scale()
      : Filter(PluginInfo{"scale",
                          "multiply every length by a factor (the unit stays; see units to convert)",
                          {},
                          {{"factor", OptionType::number, "", "scale factor, positive (required)"}},
                          true,
                          {"markers"}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    if (!context.options.has("factor")) throw Error(ErrorCode::usage, "scale needs factor=F");
    const double factor = context.options.get_number("factor");
    if (!(factor > 0)) throw Error(ErrorCode::usage, "scale factor must be positive");
    scale_lengths(clip, factor);
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(scale, "1.0.0") { registry.add(std::make_shared<Scale>()); }
