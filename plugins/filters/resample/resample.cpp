// resample:fps=F - any frame rate to any other; slerp for rotations, linear for translations.
#include <mtk/plugin/registry.hpp>

#include <cmath>

namespace {

using namespace mtk;

class Resample final : public Filter {
 public:
  Resample()
      : Filter(PluginInfo{"resample", "change the frame rate (rotations slerped, translations linear; coincident frames copied exactly)", {},
                          {{"fps", OptionType::number, "", "new frame rate, frames per second (required)"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    if (!context.options.has("fps")) throw Error(ErrorCode::usage, "resample needs fps=F");
    const double out_rate = context.options.get_number("fps");
    if (!(out_rate > 0)) throw Error(ErrorCode::usage, "resample fps must be positive");
    const Motion& in = clip.motion;
    const double in_rate = in.frame_rate;
    if (in.frame_count() == 0 || out_rate == in_rate) {
      clip.motion.frame_rate = out_rate;
      return clip;
    }
    // Output frame k is at time k / out_rate, i.e. input frame position k * in_rate / out_rate.
    const double last = in.frame_count() - 1;
    const long long frames = static_cast<long long>(std::floor(last * out_rate / in_rate + 1e-9)) + 1;
    if (frames > (1LL << 31) / std::max(1, in.joint_count()))
      throw Error(ErrorCode::usage, "resampling to " + std::to_string(out_rate) + " fps would make " + std::to_string(frames) + " frames");
    Motion out(static_cast<int>(frames), in.joint_count(), out_rate, in.translated_joints());
    const int tracks = static_cast<int>(in.translated_joints().size());
    for (int k = 0; k < out.frame_count(); ++k) {
      const double u = k * in_rate / out_rate;
      int i = static_cast<int>(std::floor(u));
      double a = u - i;
      if (i >= in.frame_count() - 1) {
        i = in.frame_count() - 1;
        a = 0;
      }
      for (int j = 0; j < in.joint_count(); ++j)
        out.rotation(k, j) = a == 0 ? in.rotation(i, j) : in.rotation(i, j).slerp(a, in.rotation(i + 1, j)).normalized();
      for (int t = 0; t < tracks; ++t)
        out.translation(k, t) = a == 0 ? in.translation(i, t) : Vec3((1 - a) * in.translation(i, t) + a * in.translation(i + 1, t));
    }
    clip.motion = std::move(out);
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(resample, "1.0.0") { registry.add(std::make_shared<Resample>()); }
