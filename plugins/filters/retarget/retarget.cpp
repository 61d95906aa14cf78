// retarget:map=FILE|PRESET - select and rename joints to a target joint set.
//
// The presets bring the common skeletons to mtk's 19-joint feature rig (the VRNN rig):
// Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, RightUpLeg, RightLeg, RightFoot,
// RightToeBase, Spine, Spine1, Neck1, Head, LeftArm, LeftForeArm, LeftHand, RightArm,
// RightForeArm, RightHand. A map file holds "Target Source" lines (# comments); a source
// "joint@end" is that joint's End Site. The output keeps world positions exactly: a joint
// whose dropped ancestors move it off its rest offset gets a translation track
// (exact=false keeps rest offsets instead).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>

#include <mtk/io.hpp>
#include <mtk/ops/retarget.hpp>
#include <mtk/plugin/input.hpp>
#include <mtk/plugin/registry.hpp>

namespace {

using namespace mtk;

// A matched map on one line (notes are single lines), and how to get it as a file.
std::string matched_note(const std::string& what, const JointMap& map, const char* save_option) {
  std::string pairs;
  for (const auto& [target, source] : map) pairs += (pairs.empty() ? "" : ", ") + target + "=" + source;
  return "retarget: no preset fits " + (what.empty() ? std::string("the skeleton") : what) + "; matched by shape and names: " + pairs +
         " (" + save_option + "=FILE saves it as a map file to edit and pass back)";
}

// Writes a map as a map file, replacing FILE only once it is whole.
void save_map(const std::string& path, const JointMap& map, const std::string& what) {
  FileOutputSink sink(path);
  sink.stream() << "# joint map of " << what << " onto mtk's feature rig: target (rig joint) then source joint\n" << joint_map_text(map);
  sink.commit();
}

FootPlanting foot_planting(const std::string& text) {
  if (text == "follow") return FootPlanting::follow;
  if (text == "lock") return FootPlanting::lock;
  return FootPlanting::off;  // the option's choices allow nothing else
}

class Retarget final : public Filter {
 public:
  Retarget()
      : Filter(PluginInfo{
            "retarget",
            "select and rename joints to a target set (presets: the 19-joint feature rig), or move the motion onto a character "
            "(to=FILE: any file an importer reads)",
            {},
            {{"map", OptionType::string, "auto",
              "a map file (Target Source per line) or a preset: " + retarget_preset_names() +
                  "; auto picks the preset that fits, else matches the skeleton by shape and names (match: always); "
                  "with to=: how the source maps onto the feature rig"},
             {"exact", OptionType::boolean, "true", "keep world positions exactly (translation tracks where dropped joints move)"},
             {"to", OptionType::path, "",
              "a character (BVH, glTF/GLB, FBX, ASF, ...): the output takes its skeleton exactly and the source's motion"},
             {"to_map", OptionType::string, "auto", "with to=: how the character maps onto the feature rig (a preset or a map file)"},
             {"scale_root", OptionType::boolean, "true", "with to=: scale the hips' path by the ratio of leg lengths"},
             {"save_map", OptionType::path, "", "write the map the source took (a preset's or a matched one) as a map file, to edit"},
             {"save_to_map", OptionType::path, "", "with to=: write the character's map as a map file"},
             {"plant_feet",
              OptionType::choice,
              "follow",
              "with to=: where the source's ankles or toes are planted, two-bone IK on the legs keeps the character's planted: "
              "follow (they drift as far as the source's do), lock (they hold still) or off",
              {"follow", "lock", "off"}}}}) {}

  // Each character read once per file version: a folder conversion retargets every clip
  // onto the same one. Keyed by path, size and modification time, so an edited character is
  // read again.
  std::shared_ptr<const Clip> character(const Registry& registry, const std::string& file, Diagnostics& diagnostics) const {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    const auto time = ec ? std::filesystem::file_time_type{} : std::filesystem::last_write_time(file, ec);
    const std::string key = file + "\n" + std::to_string(ec ? 0 : size) + "\n" + std::to_string(time.time_since_epoch().count());
    {
      std::lock_guard lock(cache_mutex_);
      for (const auto& [cached_key, cached] : cached_characters_)
        if (!ec && cached_key == key) return cached;
    }
    auto read = std::make_shared<const Clip>(read_input(registry, InputSpec{{file}}, file, diagnostics));
    if (!ec) {
      std::lock_guard lock(cache_mutex_);
      // A few characters (a pipeline may retarget onto several); the oldest goes first.
      if (cached_characters_.size() == 4) cached_characters_.erase(cached_characters_.begin());
      cached_characters_.emplace_back(key, read);
    }
    return read;
  }

  Clip apply(Clip clip, const FilterContext& context) const override {
    const Options& o = context.options;
    if (!o.has("to")) {
      std::string how;
      const JointMap map = joint_map(clip, o.get("map"), &how);
      if (how.rfind("matched", 0) == 0) context.diagnostics.note(matched_note(clip.metadata.source_path, map, "save_map"));
      if (o.has("save_map")) save_map(o.get("save_map"), map, clip.metadata.source_path);
      return retarget(clip, map, o.get_bool("exact"));
    }
    if (!context.registry) throw Error(ErrorCode::usage, "retarget to=: needs a registry to read the character");
    const std::string file = o.get("to");
    const std::shared_ptr<const Clip> character_clip = character(*context.registry, file, context.diagnostics);
    const Clip& character = *character_clip;
    const CharacterSettings settings{o.get("map"), o.get("to_map"), o.get_bool("scale_root"), foot_planting(o.get("plant_feet")), file};
    CharacterReport report;
    Clip out = retarget_to_character(clip, character, settings, &report);  // not const: returned by move
    auto list = [](const std::vector<std::string>& names) {
      std::string text;
      for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
      return text.empty() ? std::string("none") : text;
    };
    context.diagnostics.note("retarget onto " + file + ": " + std::to_string(report.pairs.size()) + " bones mapped, hips path scaled by " +
                             number_text(report.root_scale) +
                             (report.ground_lift != 0
                                  ? std::string(report.ground_lift > 0 ? ", raised" : ", lowered") + " by " +
                                        number_text(std::abs(report.ground_lift)) + " units to set the feet on the floor"
                                  : "") +
                             "; kept at rest: " + list(report.unmapped_target) + "; source joints dropped: " + list(report.dropped_source));
    const bool source_matched = report.source_map.rfind("matched", 0) == 0, target_matched = report.target_map.rfind("matched", 0) == 0;
    if (source_matched) context.diagnostics.note(matched_note(clip.metadata.source_path, report.source_joint_map, "save_map"));
    if (target_matched) context.diagnostics.note(matched_note(file, report.target_joint_map, "save_to_map"));
    if (o.has("save_map")) save_map(o.get("save_map"), report.source_joint_map, clip.metadata.source_path);
    if (o.has("save_to_map")) save_map(o.get("save_to_map"), report.target_joint_map, file);
    return out;
  }

 private:
  mutable std::mutex cache_mutex_;
  mutable std::vector<std::pair<std::string, std::shared_ptr<const Clip>>> cached_characters_;
};

}  // namespace

MTK_PLUGIN(retarget, "1.0.0") { registry.add(std::make_shared<Retarget>()); }
