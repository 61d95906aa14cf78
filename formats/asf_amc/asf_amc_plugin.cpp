// Registers the AMC (motion) and ASF (skeleton) importers.
#include "asf_amc.hpp"

#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace mtk::asf_amc {
namespace {

namespace fs = std::filesystem;

bool has_asf_extension(const fs::path& p) { return lower_extension(p) == "asf"; }

// --skeleton, else the .asf of the same name, else NN.asf beside NN_MM.amc (any prefix of
// the name up to an '_', longest first, which also finds HDM05's HDM_bd.asf for
// HDM_bd_..._120.amc), else the only .asf in the folder.
fs::path find_skeleton(const InputSource& source, const std::string& given) {
  if (!given.empty()) return given;
  if (!source.path())
    throw Error(ErrorCode::usage, "an AMC file needs its ASF skeleton: pass --skeleton FILE.asf", SourceLocation{source.name(), 0, 0});
  const fs::path amc = *source.path();
  const fs::path dir = amc.parent_path().empty() ? fs::path(".") : amc.parent_path();
  std::vector<fs::path> candidates;
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(dir, ec))
    if (item.is_regular_file(ec) && has_asf_extension(item.path())) candidates.push_back(item.path());
  std::sort(candidates.begin(), candidates.end());
  std::string stem = amc.stem().string();
  // The whole name first: backflip.asf beside backflip.amc, as some collections publish pairs.
  for (const auto& c : candidates)
    if (c.stem().string() == stem) return c;
  for (std::size_t cut = stem.rfind('_'); cut != std::string::npos && cut > 0; cut = stem.rfind('_', cut - 1)) {
    std::string prefix = stem.substr(0, cut);
    for (const auto& c : candidates)
      if (c.stem().string() == prefix) return c;
    if (cut == 0) break;
  }
  if (candidates.size() == 1) return candidates.front();
  std::string why = candidates.empty() ? "no .asf file in " + dir.string()
                                       : std::to_string(candidates.size()) + " .asf files in " + dir.string() + " and none named after it";
  throw Error(ErrorCode::bad_input, "cannot find the ASF skeleton for this AMC (" + why + "); pass --skeleton FILE.asf",
              SourceLocation{source.name(), 0, 0});
}

OptionSpec unit_option() {
  return {"unit", OptionType::string, "auto",
          "length unit of the ASF, over what its :units line says: m, cm, mm, in, ft, cmu, or metres per unit (auto: the file's)"};
}

// The unit the user gave, over the ASF's; and a word when the skeleton's stated size is no
// person's (an ASF saying ':units length m' of millimetre numbers stood 1,581 m tall).
void settle_unit(Clip& clip, const Options& options, const std::string& file, Diagnostics& diagnostics) {
  const std::string& given = options.get("unit");
  if (given != "auto") {
    const auto unit = parse_length_unit(given);
    if (!unit) throw Error(ErrorCode::usage, "unit must be m, cm, mm, in, ft, cmu, auto or a number of metres, got '" + given + "'");
    clip.metadata.metres_per_unit = unit->metres;
    clip.metadata.unit_name = unit->name;
    return;
  }
  const double height = rest_height(clip.skeleton, clip.metadata.up) * clip.metadata.metres_per_unit;
  if (height > 0 && (height < 0.3 || height > 3.0)) {
    const LengthUnit likely = guess_length_unit(rest_height(clip.skeleton, clip.metadata.up));
    char text[96];
    std::snprintf(text, sizeof text, "%.3g m", height);
    diagnostics.warning(file + ": the skeleton stands " + text + " tall in the unit its ASF states (" + clip.metadata.unit_name +
                        "), which no person does; if the numbers are in another unit, say so with --opt unit=" + likely.name);
  }
}

class AmcImporter final : public Importer {
 public:
  AmcImporter()
      : Importer(PluginInfo{
            "amc",
            "Acclaim AMC motion (CMU, HDM05) with its ASF skeleton",
            {"amc"},
            {
                {"skeleton", OptionType::path, "",
                 "ASF skeleton file (default: NAME.asf or NN.asf beside NN_MM.amc, or the only .asf there)"},
                unit_option(),
                {"fps", OptionType::string, "auto",
                 "frame rate; auto is 120, or 60 for the CMU trials CMU lists at 60 fps (subjects 33, 34, 42, 60-62, 74, 75, 77, "
                 "79, 80, 87-89, trial 136_19)"},
                max_memory_option(),
            }}) {}

  bool can_read(std::string_view head) const override {
    return head.find(":FULLY-SPECIFIED") != std::string_view::npos || head.find("#!OML:ASF") != std::string_view::npos;
  }

  Clip read(const ImportContext& context) const override {
    const InputSource& source = context.source;
    std::string skeleton_option = context.options.has("skeleton") ? context.options.get("skeleton") : std::string();
    fs::path skeleton_path = find_skeleton(source, skeleton_option);
    Skeleton skeleton;
    try {
      InputSource asf_source = InputSource::from_file(skeleton_path);
      skeleton = read_asf(asf_source, context.diagnostics);
    } catch (const Error& e) {
      // The ASF is at fault, but the user asked for the AMC: name both.
      throw Error(e.code(), e.message() + " (the skeleton of " + source.name() + ")", e.where(), e.plugin());
    }

    // AMC states no rate: where the one used came from is said (mtk info shows it).
    double fps = 0;
    std::string rate_source;
    const std::string& fps_text = context.options.get("fps");
    if (fps_text == "auto") {
      fps = cmu_frame_rate(fs::path(source.name()).filename().string());
      if (fps == 60) {
        context.diagnostics.warning(source.name() + ": CMU lists this trial at 60 fps; using 60 (override with --opt fps=...)");
        rate_source = "AMC states no rate; CMU's index lists this trial at 60 fps";
      } else {
        fps = 120;
        rate_source = "AMC states no rate; 120 fps, CMU's and HDM05's capture rate, is assumed";
      }
    } else {
      Options probe;
      probe.set("fps", fps_text);
      fps = probe.get_number("fps");
      if (!(fps > 0)) throw Error(ErrorCode::usage, "fps must be positive, got " + fps_text);
      rate_source = "--opt fps";
    }
    Clip clip = read_amc(source, skeleton, fps, context.options.get_number("max_memory"), context.diagnostics);
    clip.metadata.properties.push_back({"frame rate source", rate_source});
    settle_unit(clip, context.options, source.name() + " (its skeleton " + skeleton_path.string() + ")", context.diagnostics);
    return clip;
  }
};

class AsfImporter final : public Importer {
 public:
  AsfImporter() : Importer(make_info()) {}

  static PluginInfo make_info() {
    PluginInfo info{"asf", "Acclaim ASF skeleton (no motion: the rest pose)", {"asf"}, {unit_option()}};
    info.has_motion = false;
    return info;
  }

  bool can_read(std::string_view head) const override {
    return head.find(":bonedata") != std::string_view::npos || head.find(":hierarchy") != std::string_view::npos;
  }

  Clip read(const ImportContext& context) const override {
    Clip clip = skeleton_clip(read_asf(context.source, context.diagnostics));
    settle_unit(clip, context.options, context.source.name(), context.diagnostics);
    return clip;
  }
};

}  // namespace
}  // namespace mtk::asf_amc

MTK_PLUGIN(asf_amc, "1.0.0") {
  registry.add(std::make_shared<mtk::asf_amc::AmcImporter>());
  registry.add(std::make_shared<mtk::asf_amc::AsfImporter>());
}
