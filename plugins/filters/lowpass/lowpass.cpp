// lowpass:cutoff=HZ[,order=N] - zero-phase Butterworth on translations and rotations.
#include <mtk/plugin/registry.hpp>
#include <mtk/signal.hpp>

namespace {

using namespace mtk;

class Lowpass final : public Filter {
 public:
  Lowpass()
      : Filter(PluginInfo{"lowpass",
                          "zero-phase Butterworth low-pass (forward-backward) on translations and hemisphere-aligned quaternions",
                          {},
                          {{"cutoff", OptionType::number, "", "cutoff frequency in Hz, below half the frame rate (required)"},
                           {"order", OptionType::integer, "2", "Butterworth order of each pass (1-16); forward-backward doubles it"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    if (!context.options.has("cutoff")) throw Error(ErrorCode::usage, "lowpass needs cutoff=HZ");
    const double cutoff = context.options.get_number("cutoff");
    const double rate = clip.motion.frame_rate;
    auto sections = butterworth_lowpass(static_cast<int>(context.options.get_int("order")), cutoff, rate);
    Eigen::MatrixXd channels = motion_channels(clip.motion);
    filtfilt(sections, channels, rate, cutoff);
    set_motion_channels(clip.motion, channels);
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(lowpass, "1.0.0") { registry.add(std::make_shared<Lowpass>()); }
