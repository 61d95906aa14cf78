// resample:fps=F - any frame rate to any other; slerp for rotations, linear for translations.
#include <mtk/ops/resample.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

OptionSpec fps_option() {
  OptionSpec spec{"fps", OptionType::number, "", "new frame rate, frames per second (required)"};
  spec.minimum = 1e-3;
  spec.maximum = 1e5;
  return spec;
}

class Resample final : public Filter {
 public:
  Resample()
      : Filter(PluginInfo{"resample",
                          "change the frame rate (rotations slerped, translations linear; coincident frames copied exactly)",
                          {},
                          {fps_option(), max_memory_option()},
                          true,
                          {"markers"}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    if (!context.options.has("fps")) throw Error(ErrorCode::usage, "resample needs fps=F");
    return resample(std::move(clip), context.options.get_number("fps"), context.options.get_number("max_memory"));
  }
};

}  // namespace

MTK_PLUGIN(resample, "1.0.0") { registry.add(std::make_shared<Resample>()); }
