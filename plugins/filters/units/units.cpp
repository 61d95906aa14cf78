// units:to=m|cm|mm|in|cmu - express lengths in another unit (same physical size).
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

class Units final : public Filter {
 public:
  Units()
      : Filter(PluginInfo{"units",
                          "convert lengths to another unit (the clip knows its own: CMU ASF units are 0.056444 m)",
                          {},
                          {{"to", OptionType::string, "m", "target unit: m, cm, mm, in, ft, cmu, or metres per unit"}},
                          true,
                          {"markers"}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    auto unit = parse_length_unit(context.options.get("to"));
    if (!unit)
      throw Error(ErrorCode::usage, "unknown unit '" + context.options.get("to") + "' (m, cm, mm, in, ft, cmu, or metres per unit)");
    return to_unit(std::move(clip), *unit);
  }
};

}  // namespace

MTK_PLUGIN(units, "1.0.0") { registry.add(std::make_shared<Units>()); }
