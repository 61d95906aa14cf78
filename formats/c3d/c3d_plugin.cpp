// The "c3d" importer: optical motion capture (Vicon, Qualisys, Optotrak, Motion Analysis,
// BTS, CMU's raw trials) as markers, named point tracks beside the joints. Points marked
// invalid by a negative residual become gaps (NaN). Analog channels, events and the trial
// are described in the clip's properties (`mtk info`); the analog samples are not kept.
// When the labels are a documented marker set (Plug-in Gait, CMU's 41), a skeleton is
// solved from them (<mtk/ops/marker_sets.hpp>), so the capture converts to any format.
#include "c3d_file.hpp"

#include <mtk/ops/marker_sets.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

namespace mtk::c3d {
namespace {

constexpr std::size_t block_bytes = 512;

std::string joined(const std::vector<std::string>& items, const std::string& separator, std::size_t limit) {
  std::string out;
  for (std::size_t i = 0; i < items.size() && i < limit; ++i) out += (i ? separator : "") + items[i];
  if (items.size() > limit) out += separator + "... (" + std::to_string(items.size() - limit) + " more)";
  return out;
}

// Frames in the file: the header's first and last frame (16-bit), or TRIAL's 32-bit
// ACTUAL_START_FIELD and ACTUAL_END_FIELD when a long trial needs them.
long long frame_count(const File& file) {
  const auto start = file.numbers("TRIAL", "ACTUAL_START_FIELD", true), end = file.numbers("TRIAL", "ACTUAL_END_FIELD", true);
  if (start && end && start->size() >= 2 && end->size() >= 2) {
    const long long first = static_cast<long long>((*start)[0]) + 65536LL * static_cast<long long>((*start)[1]);
    const long long last = static_cast<long long>((*end)[0]) + 65536LL * static_cast<long long>((*end)[1]);
    if (last >= first) return last - first + 1;
  }
  const Header& h = file.header();
  return h.last_frame >= h.first_frame && h.last_frame > 0 ? h.last_frame - h.first_frame + 1 : 0;
}

std::vector<std::string> unique_names(std::vector<std::string> names, std::size_t count, Diagnostics& diagnostics,
                                      const std::string& file) {
  names.resize(count);  // labels past the point count are ignored, missing ones made up
  std::set<std::string> seen;
  std::size_t renamed = 0;
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::string& name = names[k];
    name = replace_control_characters(name, '_');
    if (name.empty()) name = "point" + std::to_string(k + 1);
    if (!seen.insert(name).second) {
      const std::string base = name;
      for (int n = 2; !seen.insert(name = base + "_" + std::to_string(n)).second; ++n) {}
      ++renamed;
    }
  }
  if (renamed > 0) diagnostics.note(file + ": " + std::to_string(renamed) + " repeated point labels were made unique with _2, _3...");
  return names;
}

struct Settings {
  std::string unit = "auto";
  std::string up = "auto";
  std::string marker_set = "auto";
  double marker_radius_mm = 7;
  double max_memory_mb = 0;
};

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

// A skeleton from the markers when they are a known set (or the set asked for).
Clip with_skeleton(Clip clip, const Settings& settings, Diagnostics& diagnostics, const std::string& name) {
  if (settings.marker_set == "none") return clip;
  std::string set = settings.marker_set;
  if (set == "auto") {
    std::vector<std::string> missing;
    set = detect_marker_set(clip.markers.names, &missing);
    if (set.empty()) {
      // Most of a known set, but not all: say what is missing, so it is no mystery.
      if (missing.size() <= 6) {
        std::string list;
        for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
        diagnostics.note(name + ": markers only: a Plug-in Gait skeleton would also need " + list);
      }
      return clip;
    }
  }
  PositionsFit fit;
  clip = skeleton_from_markers(std::move(clip), set, settings.marker_radius_mm, name, &fit);
  const double mm = clip.metadata.metres_per_unit * 1000;
  diagnostics.note(name + ": skeleton solved from the " + set + " markers; joint centres reproduced within " +
                   format("%.3g", fit.mean_error * mm) + " mm mean, " + format("%.3g", fit.max_error * mm) +
                   " mm max (--opt markerset=none keeps the markers alone)");
  clip.metadata.properties.emplace_back("marker set", set);
  return clip;
}

Clip read_c3d(const InputSource& source, const Settings& settings, Diagnostics& diagnostics) {
  const File file(source.bytes(), source.name());
  const Header& header = file.header();
  const std::string& name = source.name();

  const int points = static_cast<int>(file.number("POINT", "USED", true).value_or(header.points));
  if (points != header.points)
    diagnostics.note(name + ": POINT:USED says " + std::to_string(points) + " points, the header " + std::to_string(header.points) +
                     "; the header's count lays out the frames");
  const double scale = file.number("POINT", "SCALE").value_or(header.scale);
  const bool floats = scale < 0 || (scale == 0 && header.scale < 0);
  double rate = file.number("POINT", "RATE").value_or(header.frame_rate);
  if (!(rate > 0) || !std::isfinite(rate)) {
    if (header.frame_rate > 0 && std::isfinite(header.frame_rate))
      rate = header.frame_rate;
    else
      throw Error(ErrorCode::bad_input, "the file states no point rate (POINT:RATE and the header's rate are " + number_text(rate) + ")",
                  SourceLocation{name, 0, 0});
  }
  long long frames = frame_count(file);
  // POINT:DATA_START, or the header's when the parameter is missing or zero (some writers).
  double data_block = file.number("POINT", "DATA_START", true).value_or(0);
  if (data_block < 2) data_block = header.data_block;
  if (!(data_block >= 2))
    throw Error(ErrorCode::bad_input, "the data section is said to start in block " + number_text(data_block) + ", inside the header",
                SourceLocation{name, 0, 0});
  const std::size_t data_start = static_cast<std::size_t>(data_block - 1) * block_bytes;

  // A frame: the points (four numbers each), then the analog values.
  const std::size_t number_bytes = floats ? 4 : 2;
  const std::size_t analog_values = static_cast<std::size_t>(header.analog_per_frame);
  const std::size_t frame_bytes = (static_cast<std::size_t>(header.points) * 4 + analog_values) * number_bytes;
  const std::size_t available = data_start <= source.bytes().size() ? source.bytes().size() - data_start : 0;
  // Writers that stop a trial early leave the planned frame count in the header (an
  // Optotrak file says 1149 frames and holds 29): the frames the file holds are read, and
  // the user is told. No frame at all is an error.
  if (frames > 0 && frame_bytes > 0 && static_cast<double>(frames) * static_cast<double>(frame_bytes) > static_cast<double>(available)) {
    const long long held = static_cast<long long>(available / frame_bytes);
    if (held == 0)
      throw Error(ErrorCode::bad_input,
                  "the header says " + std::to_string(frames) + " frames of " + std::to_string(frame_bytes) + " bytes from byte " +
                      std::to_string(data_start) + ", and the file holds none of them (it was cut short)",
                  SourceLocation{name, 0, 0});
    diagnostics.warning(name + ": the header says " + std::to_string(frames) + " frames, the file holds " + std::to_string(held) +
                        " whole frames; read those (a trial stopped early, or a file cut short)");
    frames = held;
  }
  if (frames > std::numeric_limits<int>::max())
    throw Error(ErrorCode::bad_input, std::to_string(frames) + " frames are more than a clip holds", SourceLocation{name, 0, 0});
  const auto marker_count = static_cast<std::size_t>(header.points);
  const double needed = static_cast<double>(frames) * static_cast<double>(marker_count) * sizeof(Vec3);
  const double budget = motion_budget_bytes(settings.max_memory_mb, source.bytes().size());
  if (needed > budget) {
    char text[200];
    std::snprintf(text, sizeof text, "needs %lld frames x %zu markers (%.0f MB), over the memory budget of %.0f MB", frames, marker_count,
                  std::ceil(needed / 1e6), budget / 1e6);
    throw Error(ErrorCode::bad_input, std::string(text) + "; raise it with --opt max_memory=MB", SourceLocation{name, 0, 0});
  }

  Clip clip;
  clip.motion = Motion(static_cast<int>(frames), 0, rate, {});
  Markers& markers = clip.markers;
  markers.names = unique_names(file.split_texts("POINT", "LABELS"), marker_count, diagnostics, name);
  std::vector<std::string> descriptions = file.split_texts("POINT", "DESCRIPTIONS");
  bool any_description = false;
  for (const std::string& d : descriptions) any_description = any_description || !d.empty();
  if (any_description) {
    descriptions.resize(marker_count);
    for (std::string& d : descriptions) d = replace_control_characters(d, ' ');
    markers.descriptions = std::move(descriptions);
  }

  // Positions in the file's unit; a negative residual word marks a point not seen.
  markers.positions.assign(static_cast<std::size_t>(frames) * marker_count, Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  const double integer_scale = std::abs(scale) > 0 ? std::abs(scale) : 1.0;
  std::size_t gaps = 0;
  for (long long f = 0; f < frames; ++f) {
    std::size_t at = data_start + static_cast<std::size_t>(f) * frame_bytes;
    for (std::size_t k = 0; k < marker_count; ++k, at += 4 * number_bytes) {
      Vec3 p;
      bool seen;
      if (floats) {
        p = Vec3(file.read_float(at), file.read_float(at + 4), file.read_float(at + 8));
        seen = !(file.read_float(at + 12) < 0);
      } else {
        p = Vec3(file.read_int16(at), file.read_int16(at + 2), file.read_int16(at + 4)) * integer_scale;
        seen = file.read_int16(at + 6) >= 0;
      }
      if (seen && !p.allFinite())
        throw Error(ErrorCode::bad_input,
                    "frame " + std::to_string(f) + ", point '" + markers.names[k] + "': a coordinate is not a number (at byte " +
                        std::to_string(at) + ")",
                    SourceLocation{name, 0, 0});
      if (seen && p.cwiseAbs().maxCoeff() > max_length_value)
        throw Error(ErrorCode::bad_input,
                    "frame " + std::to_string(f) + ", point '" + markers.names[k] + "': position beyond " + max_length_text(),
                    SourceLocation{name, 0, 0});
      if (seen)
        markers.at(static_cast<int>(f), k) = p;
      else
        ++gaps;
    }
  }

  Metadata& m = clip.metadata;
  m.name = std::filesystem::path(name).stem().string();
  // Unit: POINT:UNITS ("mm" nearly always), unless the user says.
  const std::string stated = file.text("POINT", "UNITS").value_or("");
  std::optional<LengthUnit> unit;
  if (settings.unit != "auto") {
    unit = parse_length_unit(settings.unit);
    if (!unit) throw Error(ErrorCode::usage, "unknown unit '" + settings.unit + "' (m, cm, mm, in, ft, cmu, or metres per unit)");
  } else {
    unit = parse_length_unit(stated);
    if (!unit) {
      unit = parse_length_unit("mm");
      m.unit_guessed = true;
      diagnostics.warning(name + ": POINT:UNITS is " + (stated.empty() ? std::string("missing") : "'" + stated + "'") +
                          "; read as millimetres, what optical systems write (say otherwise with --opt unit=)");
    }
  }
  m.metres_per_unit = unit->metres;
  m.unit_name = unit->name;
  // Up: POINT:Y_SCREEN is the axis a viewer shows pointing up; Z when it says nothing.
  const std::string y_screen = file.text("POINT", "Y_SCREEN").value_or("");
  if (settings.up == "y" || settings.up == "z")
    m.up = settings.up == "y" ? UpAxis::y : UpAxis::z;
  else if (y_screen == "+Y")
    m.up = UpAxis::y;
  else {
    m.up = UpAxis::z;
    if (!y_screen.empty() && y_screen != "+Z")
      diagnostics.note(name + ": POINT:Y_SCREEN is '" + y_screen + "'; read as Z up (say otherwise with --opt up=y)");
  }

  auto& properties = m.properties;
  properties.emplace_back("c3d number format", std::string(to_string(file.format())) + (floats ? ", floats" : ", integers"));
  properties.emplace_back("markers", std::to_string(marker_count) + " at " + number_text(rate) + " Hz" +
                                         (gaps ? ", " + std::to_string(gaps) + " samples missing" : std::string()));
  if (header.first_frame > 0) properties.emplace_back("first frame", std::to_string(header.first_frame));
  // Analog channels: named and described, not kept.
  const int analog_channels =
      static_cast<int>(file.number("ANALOG", "USED", true)
                           .value_or(header.analog_samples_per_frame > 0 ? header.analog_per_frame / header.analog_samples_per_frame : 0));
  if (analog_channels > 0) {
    const double analog_rate = file.number("ANALOG", "RATE").value_or(rate * header.analog_samples_per_frame);
    std::vector<std::string> labels = file.split_texts("ANALOG", "LABELS");
    const std::vector<std::string> units = file.split_texts("ANALOG", "UNITS");
    labels.resize(static_cast<std::size_t>(analog_channels));
    for (std::size_t c = 0; c < labels.size(); ++c) {
      if (labels[c].empty()) labels[c] = "channel" + std::to_string(c + 1);
      if (c < units.size() && !units[c].empty()) labels[c] += " (" + units[c] + ")";
      labels[c] = replace_control_characters(labels[c], '_');
    }
    properties.emplace_back("analog channels", std::to_string(analog_channels) + " at " + number_text(analog_rate) +
                                                   " Hz (not kept): " + joined(labels, ", ", 64));
  }
  // Events: EVENT:LABELS at EVENT:TIMES (minutes, seconds pairs), with their contexts.
  const std::vector<std::string> event_labels = file.split_texts("EVENT", "LABELS");
  const std::vector<std::string> contexts = file.split_texts("EVENT", "CONTEXTS");
  const std::vector<double> times = file.numbers("EVENT", "TIMES").value_or(std::vector<double>{});
  std::vector<std::string> events;
  for (std::size_t e = 0; e < event_labels.size() && 2 * e + 1 < times.size(); ++e) {
    const double seconds = times[2 * e] * 60 + times[2 * e + 1];
    std::string context = e < contexts.size() ? contexts[e] : std::string();
    events.push_back(replace_control_characters((context.empty() ? "" : context + " ") + event_labels[e], '_') + " at " +
                     number_text(seconds) + " s");
  }
  if (events.empty())
    for (const auto& [label, time] : header.events)
      events.push_back(replace_control_characters(label, '_') + " at " + number_text(time) + " s");
  if (!events.empty()) properties.emplace_back("events", joined(events, ", ", 64));
  for (const char* key : {"COMPANY", "SOFTWARE", "VERSION_LABEL"})
    if (auto value = file.text("MANUFACTURER", key); value && !value->empty())
      properties.emplace_back(std::string("manufacturer ") + key, replace_control_characters(*value, '_'));
  if (marker_count == 0)
    throw Error(ErrorCode::bad_input,
                "the file holds no 3D points" + std::string(analog_channels > 0 ? " (only analog channels, which mtk does not keep)" : ""),
                SourceLocation{name, 0, 0});
  return with_skeleton(std::move(clip), settings, diagnostics, name);
}

class C3dImporter final : public Importer {
 public:
  C3dImporter()
      : Importer(PluginInfo{
            "c3d",
            "C3D optical motion capture (Intel, DEC, SGI number formats; integer or float): markers as named point "
            "tracks with their gaps",
            {"c3d"},
            {
                {"unit", OptionType::string, "auto", "length unit of the points: m, cm, mm, in, a number of metres, or auto (POINT:UNITS)"},
                {"up", OptionType::choice, "auto", "up axis of the lab: auto (POINT:Y_SCREEN, else Z), y or z", {"auto", "y", "z"}},
                {"markerset",
                 OptionType::choice,
                 "auto",
                 "skeleton from the markers: auto (when the labels are a full Plug-in Gait or CMU set), plug-in-gait, or none "
                 "(markers only)",
                 {"auto", "plug-in-gait", "none"}},
                {"marker_radius", OptionType::number, "7", "marker radius in mm (joint centres lie this much deeper)", {}, 0, 100},
                max_memory_option(),
            },
            true,
            {"markers"}}) {}

  bool can_read(std::string_view head) const override { return looks_like_c3d(head); }

  Clip read(const ImportContext& context) const override {
    Settings settings;
    settings.unit = context.options.get("unit");
    settings.up = context.options.get("up");
    settings.marker_set = context.options.get("markerset");
    settings.marker_radius_mm = context.options.get_number("marker_radius");
    settings.max_memory_mb = context.options.get_number("max_memory");
    return read_c3d(context.source, settings, context.diagnostics);
  }
};

}  // namespace
}  // namespace mtk::c3d

MTK_PLUGIN(c3d, "1.0.0") { registry.add(std::make_shared<mtk::c3d::C3dImporter>()); }
