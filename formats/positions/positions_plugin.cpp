// Registers the "positions" importer: joint positions from .npy (what HumanML3D, MDM, pose
// estimators and most motion-ML code save), solved onto a skeleton of the named layout.
#include "npy_reader.hpp"

#include <mtk/ops/positions_solve.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

#include <cstdio>

namespace mtk::positions {
namespace {

struct NamedLayout {
  const char* name;
  const char* description;
  double default_fps;  // what the datasets that use it are stored at
  PositionsLayout joints;
};

// SMPL's kinematic tree (its kintree_table), joint names as the SMPL papers give them;
// HumanML3D and MDM keep its first 22 joints (no hands), at 20 fps.
const std::vector<std::string> smpl_names = {"pelvis",     "left_hip",    "right_hip",    "spine1",      "left_knee",     "right_knee",
                                             "spine2",     "left_ankle",  "right_ankle",  "spine3",      "left_foot",     "right_foot",
                                             "neck",       "left_collar", "right_collar", "head",        "left_shoulder", "right_shoulder",
                                             "left_elbow", "right_elbow", "left_wrist",   "right_wrist", "left_hand",     "right_hand"};
const std::vector<int> smpl_parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

const std::vector<NamedLayout>& layouts() {
  static const std::vector<NamedLayout> all = {
      {"smpl22",
       "HumanML3D / MDM / T2M: SMPL's first 22 joints, 20 fps",
       20,
       {{smpl_names.begin(), smpl_names.begin() + 22}, {smpl_parents.begin(), smpl_parents.begin() + 22}}},
      {"smpl24", "SMPL's 24 joints (AMASS, VIBE, 4DHumans joint outputs)", 30, {smpl_names, smpl_parents}},
      // Human3.6M's 17-joint subset as VideoPose3D and most 3D pose estimators write it.
      {"h36m17",
       "Human3.6M 17 (VideoPose3D, MotionBERT, most 3D pose lifters), 50 fps",
       50,
       {{"hip", "right_hip", "right_knee", "right_foot", "left_hip", "left_knee", "left_foot", "spine", "thorax", "neck", "head",
         "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist"},
        {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15}}},
  };
  return all;
}

std::string layout_names() {
  std::string out;
  for (const NamedLayout& l : layouts()) out += (out.empty() ? "" : ", ") + std::string(l.name);
  return out;
}

class PositionsImporter final : public Importer {
 public:
  PositionsImporter()
      : Importer(
            PluginInfo{"positions",
                       "joint positions (.npy, frames x joints x 3) in a named layout, solved onto a skeleton",
                       {"npy"},
                       {{"layout", OptionType::string, "auto",
                         "joint layout: " + layout_names() + ", or auto (by the joint count, where only one layout has it)"},
                        {"fps", OptionType::number, "0", "frame rate (0: the layout's own: smpl22 20, smpl24 30, h36m17 50)", {}, 0, 10000},
                        {"unit", OptionType::string, "m", "length unit of the positions: m, cm, mm, in, ft, cmu, or metres per unit"},
                        {"up", OptionType::choice, "y", "up axis of the positions", {"y", "z"}},
                        max_memory_option()}}) {}

  bool can_read(std::string_view head) const override { return head.substr(0, 6) == std::string_view("\x93NUMPY", 6); }

  Clip read(const ImportContext& context) const override {
    const InputSource& source = context.source;
    auto fail = [&](const std::string& why) { return Error(ErrorCode::bad_input, why, SourceLocation{source.name(), 0, 0}); };
    const NpyArray array = read_npy(source, motion_budget_bytes(context.options.get_number("max_memory"), source.bytes().size()));
    // (frames, joints, 3), or one pose (joints, 3).
    std::vector<std::size_t> shape = array.shape;
    if (shape.size() == 2) shape.insert(shape.begin(), 1);
    if (shape.size() != 3 || shape[2] != 3) {
      std::string text;
      for (std::size_t n : array.shape) text += (text.empty() ? "" : ", ") + std::to_string(n);
      throw fail("positions are (frames, joints, 3); this array is (" + text + ")");
    }
    const int frames = static_cast<int>(shape[0]), joints = static_cast<int>(shape[1]);
    const NamedLayout* layout = nullptr;
    const std::string wanted = context.options.get("layout");
    for (const NamedLayout& l : layouts())
      if (wanted == "auto" ? static_cast<int>(l.joints.names.size()) == joints : wanted == l.name) layout = &l;
    if (!layout)
      throw Error(wanted == "auto" ? ErrorCode::bad_input : ErrorCode::usage,
                  wanted == "auto"
                      ? "no layout has " + std::to_string(joints) + " joints (" + layout_names() + "): name one with --opt layout="
                      : "unknown layout '" + wanted + "' (" + layout_names() + ")",
                  SourceLocation{source.name(), 0, 0});
    if (static_cast<int>(layout->joints.names.size()) != joints)
      throw fail("layout " + std::string(layout->name) + " has " + std::to_string(layout->joints.names.size()) + " joints, the array " +
                 std::to_string(joints));
    if (frames < 1) throw fail("the array holds no frame");
    const double fps = context.options.get_number("fps") > 0 ? context.options.get_number("fps") : layout->default_fps;
    if (context.options.get_number("fps") <= 0) {
      char text[160];
      std::snprintf(text, sizeof text, "%s: %s positions taken at %g fps, the layout's own (--opt fps= to say otherwise)",
                    source.name().c_str(), layout->name, fps);
      context.diagnostics.note(text);
    }
    std::vector<Vec3> positions(static_cast<std::size_t>(frames) * static_cast<std::size_t>(joints));
    for (std::size_t i = 0; i < positions.size(); ++i)
      positions[i] = Vec3(array.values[3 * i], array.values[3 * i + 1], array.values[3 * i + 2]);
    PositionsFit fit;
    Clip clip = clip_from_positions(positions, frames, layout->joints, fps, source.name(), &fit);
    clip.metadata.source_format = "positions";
    clip.metadata.up = context.options.get("up") == "z" ? UpAxis::z : UpAxis::y;
    const std::optional<LengthUnit> unit = parse_length_unit(context.options.get("unit"));
    if (!unit)
      throw Error(ErrorCode::usage,
                  "unit must be m, cm, mm, in, ft, cmu or a positive number of metres per unit (got '" + context.options.get("unit") + "')",
                  SourceLocation{source.name(), 0, 0});
    clip.metadata.metres_per_unit = unit->metres;
    clip.metadata.unit_name = unit->name.empty() ? length_unit_name(unit->metres) : unit->name;
    char text[200];
    std::snprintf(text, sizeof text,
                  "%s: solved onto the %s skeleton; joint positions reproduced within %.3g mean, %.3g max (the file's units)",
                  source.name().c_str(), layout->name, fit.mean_error, fit.max_error);
    context.diagnostics.note(text);
    return clip;
  }
};

}  // namespace
}  // namespace mtk::positions

MTK_PLUGIN(positions, "1.0.0") { registry.add(std::make_shared<mtk::positions::PositionsImporter>()); }
