// trim:start=S,end=E (frames, end exclusive) or trim:start_time=T0,end_time=T1 (seconds).
#include <mtk/plugin/registry.hpp>

#include <cmath>

namespace {

using namespace mtk;

class Trim final : public Filter {
 public:
  Trim()
      : Filter(PluginInfo{"trim",
                          "keep frames [start, end) or times [start_time, end_time)",
                          {},
                          {{"start", OptionType::integer, "", "first frame kept (0-based)"},
                           {"end", OptionType::integer, "", "first frame dropped after the kept range (default: the end)"},
                           {"start_time", OptionType::number, "", "first time kept, seconds"},
                           {"end_time", OptionType::number, "", "time at which the kept range ends, seconds"}},
                          true,
                          {"markers"}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    const Options& o = context.options;
    const int frames = clip.motion.frame_count();
    const double rate = clip.motion.frame_rate;
    if ((o.has("start") || o.has("end")) && (o.has("start_time") || o.has("end_time")))
      throw Error(ErrorCode::usage, "trim takes frames (start, end) or times (start_time, end_time), not both");
    long long start = 0, end = frames;
    // A time maps to the first frame at or after it.
    auto frame_at = [&](double seconds) { return static_cast<long long>(std::ceil(seconds * rate - 1e-9)); };
    if (o.has("start")) start = o.get_int("start");
    if (o.has("end")) end = o.get_int("end");
    if (o.has("start_time")) start = frame_at(o.get_number("start_time"));
    if (o.has("end_time")) end = frame_at(o.get_number("end_time"));
    if (start < 0) throw Error(ErrorCode::usage, "trim start " + std::to_string(start) + " is before the first frame");
    if (end > frames)
      throw Error(ErrorCode::usage, "trim end " + std::to_string(end) + " is past the clip's " + std::to_string(frames) + " frames");
    if (start >= end)
      throw Error(ErrorCode::usage, "trim keeps no frames (start " + std::to_string(start) + ", end " + std::to_string(end) + ")");
    clip.motion = clip.motion.slice(static_cast<int>(start), static_cast<int>(end));
    if (!clip.contacts.empty()) clip.contacts = clip.contacts.slice(static_cast<int>(start), static_cast<int>(end));
    if (!clip.markers.empty()) clip.markers = clip.markers.slice(static_cast<int>(start), static_cast<int>(end));
    return clip;
  }
};

}  // namespace

MTK_PLUGIN(trim, "1.0.0") { registry.add(std::make_shared<Trim>()); }
