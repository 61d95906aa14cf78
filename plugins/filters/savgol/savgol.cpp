// savgol:window=W,order=P - Savitzky-Golay smoothing on translations and rotations.
#include <mtk/plugin/registry.hpp>
#include <mtk/signal.hpp>

namespace {

using namespace mtk;

class Savgol final : public Filter {
 public:
  Savgol()
      : Filter(PluginInfo{"savgol",
                          "Savitzky-Golay smoothing on translations and hemisphere-aligned quaternions",
                          {},
                          {{"window", OptionType::integer, "9", "window length in frames (odd)"},
                           {"order", OptionType::integer, "3", "polynomial order, below the window"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    Eigen::MatrixXd channels = motion_channels(clip.motion);
    savitzky_golay(channels, static_cast<int>(context.options.get_int("window")), static_cast<int>(context.options.get_int("order")));
    set_motion_channels(clip.motion, channels);
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(savgol, "1.0.0") { registry.add(std::make_shared<Savgol>()); }
