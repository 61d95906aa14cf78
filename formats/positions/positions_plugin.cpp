// Registers the "positions" importer: joint positions from .npy, .npz, MDM's results.npy or
// mtk's positions CSV (what HumanML3D, MDM, pose estimators and most motion-ML code save,
// and what mtk's npz and csv exporters write), solved onto a skeleton of the named layout
// or the file's own tree; and AMASS .npz (SMPL-family parameters) on the user's body model.
#include "amass.hpp"
#include "csv_positions.hpp"
#include "layouts.hpp"

#include <mtk/fk.hpp>
#include <mtk/npy.hpp>
#include <mtk/ops/positions_solve.hpp>
#include <mtk/ops/retarget.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

namespace mtk::positions {
namespace {

std::string format(const char* pattern, double a, double b = 0, double c = 0) {
  char text[256];
  std::snprintf(text, sizeof text, pattern, a, b, c);
  return text;
}

// What the file holds: the positions and, from a .npz, what mtk's exporter writes beside them.
struct Contents {
  npy::Array positions;
  std::optional<Layout> layout;  // from `parents` and `joint_names`
  std::optional<double> fps, metres_per_unit;
  std::string up;
  std::string prompt;         // MDM: the text the motion was generated from
  int samples = 0;            // MDM: how many samples the file holds (each read by --opt sample=)
  bool unit_unknown = false;  // a CSV: the unit is guessed from the body's height
};

Contents read_csv(const InputSource& source, const std::string& hierarchy, double budget, Diagnostics& diagnostics) {
  CsvPositions csv = read_positions_csv(source, hierarchy, budget);
  Contents contents;
  contents.positions.kind = 'f';
  contents.positions.shape = {static_cast<std::size_t>(csv.frames), csv.names.size(), 3};
  contents.positions.numbers.reserve(csv.points.size() * 3);
  for (const Vec3& p : csv.points) contents.positions.numbers.insert(contents.positions.numbers.end(), {p.x(), p.y(), p.z()});
  if (csv.fps > 0) contents.fps = csv.fps;
  contents.layout = std::move(csv.layout);
  contents.unit_unknown = true;
  if (!csv.hierarchy_file.empty()) diagnostics.note(source.name() + ": the joints' tree from " + csv.hierarchy_file);
  return contents;
}

// MDM's results.npy: a pickled dict whose 'motion' is (samples, joints, 3, frames), with
// 'lengths' (the frames of each sample) and 'text' (each sample's prompt). One sample is
// read, by `sample`; the note says how many there are.
Contents read_mdm_results(const InputSource& source, double budget, int sample, Diagnostics& diagnostics) {
  auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source.name(), 0, 0}); };
  const npy::PickledDict dict = npy::read_pickled_dict(source.bytes(), source.name(), budget);
  const npy::Array* motion = dict.array("motion");
  if (!motion) {
    std::string keys;
    for (const auto& [k, a] : dict.arrays) keys += (keys.empty() ? "" : ", ") + k;
    throw fail("the pickled dict has no 'motion' array (as MDM's results.npy holds; its arrays: " + (keys.empty() ? "none" : keys) + ")");
  }
  if (motion->kind == 'U' || motion->shape.size() != 4 || motion->shape[2] != 3)
    throw fail("'motion' is (samples, joints, 3, frames) in MDM's results.npy; this one is " + motion->shape_text());
  const std::size_t samples = motion->shape[0], joints = motion->shape[1], frames = motion->shape[3];
  if (samples == 0 || frames == 0) throw fail("'motion' holds no sample or no frame");
  if (sample < 0 || static_cast<std::size_t>(sample) >= samples)
    throw Error(ErrorCode::usage,
                "sample " + std::to_string(sample) + " of " + std::to_string(samples) + " (0 to " + std::to_string(samples - 1) + ")",
                SourceLocation{source.name(), 0, 0});
  std::size_t length = frames;
  if (const npy::Array* lengths = dict.array("lengths"); lengths && lengths->kind != 'U' && lengths->size() == samples) {
    const double l = lengths->numbers[static_cast<std::size_t>(sample)];
    if (l >= 1 && l <= static_cast<double>(frames)) length = static_cast<std::size_t>(l);
  }
  Contents contents;
  contents.positions.kind = 'f';
  contents.positions.shape = {length, joints, 3};
  contents.positions.numbers.resize(length * joints * 3);
  for (std::size_t f = 0; f < length; ++f)
    for (std::size_t j = 0; j < joints; ++j)
      for (std::size_t c = 0; c < 3; ++c)
        contents.positions.numbers[(f * joints + j) * 3 + c] =
            motion->numbers[((static_cast<std::size_t>(sample) * joints + j) * 3 + c) * frames + f];
  contents.samples = static_cast<int>(samples);
  if (const auto* text = dict.text("text"); text && static_cast<std::size_t>(sample) < text->size())
    contents.prompt = (*text)[static_cast<std::size_t>(sample)];
  diagnostics.note(source.name() + ": MDM results with " + std::to_string(samples) + " samples; read sample " + std::to_string(sample) +
                   (contents.prompt.empty() ? std::string() : " (\"" + contents.prompt + "\")") + ", " + std::to_string(length) +
                   " frames (--opt sample= picks another)");
  return contents;
}

// An .npz of positions: `positions`, and what mtk's npz exporter writes beside them.
Contents read_npz(const npy::ArchiveReader& archive, const InputSource& source) {
  Contents contents;
  if (!archive.has("positions")) {
    std::string names;
    for (const std::string& n : archive.names()) names += (names.empty() ? "" : ", ") + n;
    throw Error(ErrorCode::bad_input, "the archive has no 'positions' array (it holds: " + (names.empty() ? "nothing" : names) + ")",
                SourceLocation{source.name(), 0, 0});
  }
  contents.positions = archive.array("positions");
  auto scalar = [&](const std::string& name) -> std::optional<double> {
    if (!archive.has(name)) return std::nullopt;
    const npy::Array a = archive.array(name);
    if (a.kind == 'U' || a.size() != 1)
      throw Error(ErrorCode::bad_input, "'" + name + "' must be one number, not " + a.shape_text(), SourceLocation{source.name(), 0, 0});
    return a.numbers[0];
  };
  contents.fps = scalar("fps");
  contents.metres_per_unit = scalar("metres_per_unit");
  if (archive.has("up")) {
    const npy::Array up = archive.array("up");
    if (up.kind == 'U' && up.size() == 1)
      for (char c : up.texts[0]) contents.up += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));  // mtk writes "Y"
  }
  if (archive.has("parents") != archive.has("joint_names"))
    throw Error(ErrorCode::bad_input,
                "the archive has '" + std::string(archive.has("parents") ? "parents" : "joint_names") + "' without '" +
                    (archive.has("parents") ? "joint_names" : "parents") + "': give both or neither",
                SourceLocation{source.name(), 0, 0});
  if (archive.has("parents")) {
    const npy::Array parents = archive.array("parents"), names = archive.array("joint_names");
    if (parents.kind == 'U' || parents.kind == 'f' || parents.shape.size() != 1 || names.kind != 'U' || names.shape.size() != 1 ||
        names.size() != parents.size())
      throw Error(ErrorCode::bad_input, "'parents' must be integers and 'joint_names' text, one of each per joint",
                  SourceLocation{source.name(), 0, 0});
    Layout layout;
    layout.name = "file's own";
    layout.names = names.texts;
    for (double p : parents.numbers) layout.parents.push_back(p < 0 ? -1 : p > 1e6 ? 1000000 : static_cast<int>(p));
    contents.layout = std::move(layout);
  }
  return contents;
}

class PositionsImporter final : public Importer {
 public:
  PositionsImporter()
      : Importer(PluginInfo{
            "positions",
            "joint positions (.npy frames x joints x 3 or 4, .npz with 'positions', MDM's results.npy, mtk's positions CSV) in a named "
            "layout or the file's own tree, solved onto a "
            "skeleton; AMASS .npz (SMPL-family poses) on the user's body model",
            {"npy", "npz", "csv"},
            {{"layout", OptionType::string, "auto",
              "joint layout: " + layout_names() + "; auto: the .npz's own parents and joint_names, or the layout with that joint count"},
             {"fps", OptionType::number, "0", "frame rate (0: the .npz's, or the layout's own)", {}, 0, 10000},
             {"unit", OptionType::string, "auto",
              "length unit of the positions: m, cm, mm, in, ft, cmu, or metres per unit (auto: the .npz's metres_per_unit, or m)"},
             {"up",
              OptionType::choice,
              "auto",
              "up axis of the positions (-y: camera coordinates, y down and z forward, turned upright)",
              {"auto", "y", "z", "-y"}},
             {"smooth", OptionType::string, "auto",
              "auto (smooth only positions whose bone lengths vary, by the noise that shows), off, or the noise in the file's units"},
             {"body_model", OptionType::path, "", "for AMASS .npz (SMPL, SMPL-H, SMPL-X parameters): the body model's model.npz"},
             {"feet",
              OptionType::choice,
              "auto",
              "lock: hold planted ankles and toes still (two-bone IK on the legs); off; auto: lock when the positions were smoothed",
              {"auto", "lock", "off"}},
             {"hierarchy_file", OptionType::path, "",
              "for a positions CSV: its hierarchy file (default: <stem>_hierarchy.csv beside it, as mtk writes it)"},
             {"sample", OptionType::integer, "0", "which sample of MDM's results.npy (a pickled dict of samples) to read", {}, 0, 1000000},
             {"min_confidence",
              OptionType::number,
              "0.3",
              "in a fourth channel (x, y, z, confidence), points below this count as missing",
              {},
              0,
              1},
             max_memory_option()}}) {}

  bool can_read(std::string_view head) const override {
    return head.substr(0, 6) == std::string_view("\x93NUMPY", 6) || npy::looks_like_npz(head) || looks_like_positions_csv(head);
  }

  Clip read(const ImportContext& context) const override {
    const InputSource& source = context.source;
    auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source.name(), 0, 0}); };
    const double budget = motion_budget_bytes(context.options.get_number("max_memory"), source.bytes().size());
    Contents contents;
    if (source.extension() == "csv" || looks_like_positions_csv(source.head())) {
      contents = read_csv(source, context.options.has("hierarchy_file") ? context.options.get("hierarchy_file") : std::string(), budget,
                          context.diagnostics);
    } else if (npy::holds_objects(source.bytes())) {
      contents = read_mdm_results(source, budget, static_cast<int>(context.options.get_number("sample")), context.diagnostics);
    } else if (npy::looks_like_npz(source.bytes())) {
      const npy::ArchiveReader archive(source.bytes(), source.name(), budget);
      if (is_amass(archive)) {
        Clip clip = read_amass(archive, source.name(),
                               context.options.has("body_model") ? context.options.get("body_model") : std::string(), context.diagnostics);
        clip.metadata.source_format = "positions";
        return clip;
      }
      contents = read_npz(archive, source);
    } else {
      contents.positions = npy::read_array(source.bytes(), source.name(), budget);
    }
    const npy::Array& array = contents.positions;
    if (array.kind == 'U') throw fail("the positions are text, not numbers");
    // (frames, joints, 3 or 4), or one pose (joints, 3 or 4).
    std::vector<std::size_t> shape = array.shape;
    if (shape.size() == 2) shape.insert(shape.begin(), 1);
    if (shape.size() != 3 || (shape[2] != 3 && shape[2] != 4))
      throw fail("positions are (frames, joints, 3), or (frames, joints, 4) with a confidence; this array is " + array.shape_text());
    if (shape[0] < 1) throw fail("the array holds no frame");
    if (shape[1] > 100000) throw fail("the array has " + std::to_string(shape[1]) + " joints");
    const int frames = static_cast<int>(shape[0]), columns = static_cast<int>(shape[1]), channels = static_cast<int>(shape[2]);

    const std::string wanted = context.options.get("layout");
    Layout layout;
    if (wanted == "auto" && contents.layout) {
      layout = *contents.layout;
      if (static_cast<int>(layout.names.size()) != columns)
        throw fail("the archive names " + std::to_string(layout.names.size()) + " joints, its positions hold " + std::to_string(columns));
    } else {
      layout = find_layout(wanted, columns, source.name());
    }
    if (channels == 4 && !layout.confidence)
      throw fail("a fourth channel (confidence) is read for layouts that have one (coco17, blazepose33, body25), not " + layout.name);
    const OrderedLayout ordered = order_layout(layout, source.name());

    // The file's points, missing ones (NaN, or below the confidence asked) as NaN.
    const double min_confidence = context.options.get_number("min_confidence");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::size_t low_confidence = 0;
    std::vector<Vec3> points(static_cast<std::size_t>(frames) * static_cast<std::size_t>(columns));
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double* v = array.numbers.data() + static_cast<std::size_t>(channels) * i;
      points[i] = Vec3(v[0], v[1], v[2]);
      if (channels == 4 && !(v[3] >= min_confidence)) points[i] = Vec3::Constant(nan), ++low_confidence;
    }
    const std::string up = context.options.get("up") == "auto" ? (contents.up.empty() ? "y" : contents.up) : context.options.get("up");
    if (up != "y" && up != "z" && up != "-y") throw fail("the archive's 'up' is '" + up + "' (y or z)");
    if (up == "-y")
      for (Vec3& p : points) p = Vec3(p.x(), -p.y(), -p.z());  // half a turn about x
    PositionsLayout joints;
    for (const OrderedJoint& j : ordered.joints) joints.names.push_back(j.name), joints.parents.push_back(j.parent);
    // Missing points are filled per file column first, then the midpoint joints made from them.
    const std::size_t filled = fill_missing_positions(points, frames, layout.names, source.name());
    std::vector<Vec3> positions = ordered_positions(ordered, points, frames, columns);

    const double noise_in_file = estimate_position_noise(positions, frames, joints);
    double smoothing_noise = 0;
    const std::string smooth = context.options.get("smooth");
    if (smooth == "auto") {
      // Positions of a rigid skeleton (mocap solved, SMPL FK, HumanML3D) have bones of
      // constant length and are left exactly as they are; noisy ones are smoothed by it.
      if (noise_in_file > 1e-3 * typical_bone_length(positions, frames, joints.parents)) smoothing_noise = noise_in_file;
    } else if (smooth != "off") {
      char* end = nullptr;
      smoothing_noise = std::strtod(smooth.c_str(), &end);
      if (end == smooth.c_str() || *end != '\0' || !(smoothing_noise >= 0) || !std::isfinite(smoothing_noise))
        throw Error(ErrorCode::usage, "smooth must be auto, off or a noise level of 0 or more (got '" + smooth + "')",
                    SourceLocation{source.name(), 0, 0});
    }
    const std::vector<Vec3> unsmoothed = smoothing_noise > 0 ? positions : std::vector<Vec3>();
    const double strength = smooth_positions(positions, frames, static_cast<int>(joints.names.size()), smoothing_noise);

    const bool file_rate = contents.fps && *contents.fps > 0 && std::isfinite(*contents.fps);
    const double fps = context.options.get_number("fps") > 0 ? context.options.get_number("fps")
                       : file_rate                           ? *contents.fps
                                                             : layout.default_fps;
    if (context.options.get_number("fps") <= 0 && !file_rate)
      context.diagnostics.note(source.name() + ": " + layout.name + " positions taken at " + format("%g", fps) +
                               " fps, the layout's own (--opt fps= to say otherwise)");
    PositionsFit fit;
    Clip clip = clip_from_positions(positions, frames, joints, fps, source.name(), &fit);
    clip.metadata.source_format = "positions";
    if (!contents.prompt.empty()) clip.metadata.properties.emplace_back("text", contents.prompt);
    if (contents.samples > 0) clip.metadata.properties.emplace_back("samples", std::to_string(contents.samples));
    clip.metadata.up = up == "z" ? UpAxis::z : UpAxis::y;
    const std::string unit_text = context.options.get("unit");
    if (unit_text == "auto" && contents.unit_unknown) {
      const LengthUnit unit = guess_length_unit(standing_height(clip));
      clip.metadata.metres_per_unit = unit.metres;
      clip.metadata.unit_name = unit.name;
      clip.metadata.unit_guessed = true;
    } else if (unit_text == "auto" && contents.metres_per_unit && *contents.metres_per_unit > 0 &&
               std::isfinite(*contents.metres_per_unit)) {
      clip.metadata.metres_per_unit = *contents.metres_per_unit;
      clip.metadata.unit_name = length_unit_name(*contents.metres_per_unit);
    } else {
      const std::optional<LengthUnit> unit = parse_length_unit(unit_text == "auto" ? "m" : unit_text);
      if (!unit)
        throw Error(ErrorCode::usage,
                    "unit must be auto, m, cm, mm, in, ft, cmu or a positive number of metres per unit (got '" + unit_text + "')",
                    SourceLocation{source.name(), 0, 0});
      clip.metadata.metres_per_unit = unit->metres;
      clip.metadata.unit_name = unit->name.empty() ? length_unit_name(unit->metres) : unit->name;
    }

    if (filled > 0)
      context.diagnostics.note(
          source.name() + ": " + std::to_string(filled) + " missing points (" +
          (low_confidence ? std::to_string(low_confidence) + " below confidence " + format("%g", min_confidence) + ", " : std::string()) +
          "the rest NaN) filled in time from their joint's nearest known frames");
    if (strength > 0) {
      double moved = 0;
      for (std::size_t i = 0; i < positions.size(); ++i) moved += (positions[i] - unsmoothed[i]).norm();
      context.diagnostics.note(source.name() + ": bone lengths vary by a noise of " + format("%.3g", noise_in_file) +
                               " (the file's units); smoothed to that level (" +
                               format("%.3g", moved / static_cast<double>(positions.size())) +
                               " mean change; --opt smooth=off keeps them as they are)");
    }
    // The fit, and the joints that fit worst: those where the file's skeleton is not rigid.
    std::vector<int> worst(joints.names.size());
    for (std::size_t j = 0; j < worst.size(); ++j) worst[j] = static_cast<int>(j);
    std::sort(worst.begin(), worst.end(), [&](int a, int b) {
      return fit.joint_max_error[static_cast<std::size_t>(a)] > fit.joint_max_error[static_cast<std::size_t>(b)];
    });
    std::string worst_text;
    const double negligible = 1e-6 * typical_bone_length(positions, frames, joints.parents);
    for (std::size_t k = 0; k < std::min<std::size_t>(3, worst.size()); ++k)
      if (fit.joint_max_error[static_cast<std::size_t>(worst[k])] > negligible)
        worst_text += (worst_text.empty() ? "; worst " : ", ") + joints.names[static_cast<std::size_t>(worst[k])] + " " +
                      format("%.3g", fit.joint_max_error[static_cast<std::size_t>(worst[k])]);
    context.diagnostics.note(source.name() + ": solved onto the " + layout.name + " skeleton; joint positions reproduced within " +
                             format("%.3g mean, %.3g max", fit.mean_error, fit.max_error) + (strength > 0 ? " of the smoothed ones" : "") +
                             " (the file's units" + worst_text + ")");

    // Feet: smoothing leaves a noisy estimate's planted foot drifting a little; where the
    // contacts detector finds the ankles or toes planted, two-bone IK on the legs holds
    // them still (the retarget onto the clip's own skeleton, its feet locked).
    const std::string feet = context.options.get("feet");
    if (feet == "lock" || (feet == "auto" && strength > 0)) {
      try {
        CharacterSettings lock;
        lock.plant_feet = FootPlanting::lock;
        lock.scale_root = false;
        lock.character_name = source.name();
        Clip planted = retarget_to_character(clip, clip, lock);
        planted.metadata = clip.metadata;
        clip = std::move(planted);
        context.diagnostics.note(source.name() + ": feet held still where they are planted (--opt feet=off leaves them)");
      } catch (const Error& e) {
        if (feet == "lock") throw;
        context.diagnostics.note(source.name() + ": feet not planted: " + e.message());
      }
    }
    return clip;
  }
};

}  // namespace
}  // namespace mtk::positions

MTK_PLUGIN(positions, "1.0.0") { registry.add(std::make_shared<mtk::positions::PositionsImporter>()); }
