// Two plugins a studio pipeline wants and mtk does not ship:
//  - filter "ground": puts the lowest point the feet reach on the floor (mocap volumes are
//    rarely calibrated to the floor), shifting the whole clip vertically;
//  - exporter "json-positions": world joint positions per frame as JSON, ready for a web
//    viewer (three.js, d3) without any BVH parsing.
#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <limits>

namespace {

using namespace mtk;

int up_index(const Clip& clip) { return clip.metadata.up == UpAxis::y ? 1 : 2; }

class Ground final : public Filter {
 public:
  Ground()
      : Filter(PluginInfo{"ground",
                          "shift the clip vertically so its lowest joint or end site touches the floor",
                          {},
                          {{"height", OptionType::number, "0", "floor height, in the clip's units"},
                           {"percentile", OptionType::number, "0",
                            "use this percentile of the per-frame lowest points (0-50), robust to a stray frame"}}}) {}

  Clip apply(Clip clip, const FilterContext& context) const override {
    const double floor_height = context.options.get_number("height");
    const double percentile = context.options.get_number("percentile");
    if (percentile < 0 || percentile > 50) throw Error(ErrorCode::usage, "ground percentile must be 0 to 50");
    const int up = up_index(clip);
    const Motion& m = clip.motion;
    if (m.frame_count() == 0) return clip;
    auto joints = world_positions(clip);
    auto tips = world_end_sites(clip.skeleton, m, 0, m.frame_count());
    const std::size_t per_frame = static_cast<std::size_t>(clip.skeleton.size()),
                      tips_per_frame = tips.size() / static_cast<std::size_t>(m.frame_count());
    std::vector<double> lowest(static_cast<std::size_t>(m.frame_count()), std::numeric_limits<double>::infinity());
    for (std::size_t f = 0; f < lowest.size(); ++f) {
      for (std::size_t j = 0; j < per_frame; ++j) lowest[f] = std::min(lowest[f], joints[f * per_frame + j][up]);
      for (std::size_t t = 0; t < tips_per_frame; ++t) lowest[f] = std::min(lowest[f], tips[f * tips_per_frame + t][up]);
    }
    auto nth = lowest.begin() + static_cast<std::ptrdiff_t>(percentile / 100.0 * static_cast<double>(lowest.size() - 1));
    std::nth_element(lowest.begin(), nth, lowest.end());
    const double shift = floor_height - *nth;
    for (int j = 0; j < clip.skeleton.size(); ++j) {
      if (clip.skeleton[j].parent >= 0) continue;
      int track = m.track_of(j);
      if (track < 0)
        clip.skeleton[j].offset[up] += shift;
      else
        for (int f = 0; f < m.frame_count(); ++f) clip.motion.translation(f, track)[up] += shift;
    }
    return clip;
  }
};

class JsonPositions final : public Exporter {
 public:
  JsonPositions()
      : Exporter(PluginInfo{"json-positions",
                            "world joint positions per frame as JSON (fps, joints with parents, frames)",
                            {"json"},
                            {{"metres", OptionType::boolean, "true", "convert positions to metres"}}}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    const double scale = context.options.get_bool("metres") ? clip.metadata.metres_per_unit : 1.0;
    nlohmann::json doc;
    doc["fps"] = clip.motion.frame_rate;
    doc["up"] = to_string(clip.metadata.up);
    doc["unit_metres"] = context.options.get_bool("metres") ? 1.0 : clip.metadata.metres_per_unit;
    for (const Joint& j : clip.skeleton.joints) doc["joints"].push_back({{"name", j.name}, {"parent", j.parent}});
    auto p = world_positions(clip);
    const auto n = static_cast<std::size_t>(clip.skeleton.size());
    doc["frames"] = nlohmann::json::array();
    for (std::size_t f = 0; f * n < p.size(); ++f) {
      nlohmann::json frame = nlohmann::json::array();
      for (std::size_t j = 0; j < n; ++j)
        for (int a = 0; a < 3; ++a) frame.push_back(p[f * n + j][a] * scale);
      doc["frames"].push_back(std::move(frame));
    }
    context.sink.stream() << doc.dump() << "\n";
  }
};

}  // namespace

MTK_PLUGIN(studio, "1.0.0") {
  registry.add(std::make_shared<Ground>());
  registry.add(std::make_shared<JsonPositions>());
}
