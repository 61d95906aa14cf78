// mtk info FILE: what a motion file holds.
#include "cli.hpp"

#include <mtk/fk.hpp>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

namespace mtk::cli {

namespace {

struct InfoSettings {
  InputSpec input;
  bool json = false;
  bool joints = false;
};

std::string layout_of(const Joint& joint) {
  std::string out;
  for (Channel c : joint.channels) out += (out.empty() ? "" : " ") + std::string(to_string(c));
  return out.empty() ? "none" : out;
}

// "tx ty tz rx ry rz x1 (root), rx ry rz x16, ..." in order of first appearance.
std::vector<std::pair<std::string, std::vector<std::string>>> layout_groups(const Skeleton& skeleton) {
  std::vector<std::pair<std::string, std::vector<std::string>>> groups;
  for (const Joint& j : skeleton.joints) {
    std::string key = layout_of(j);
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == key; });
    if (it == groups.end())
      groups.push_back({key, {j.name}});
    else
      it->second.push_back(j.name);
  }
  return groups;
}

// A JSON string's inside: valid UTF-8 (a Latin-1 file name's bytes become U+FFFD), control
// characters and DEL as \u escapes.
std::string json_escape(const std::string& text) {
  std::string out;
  for (unsigned char c : valid_utf8(text)) {
    if (c == '"' || c == '\\')
      out += '\\', out += static_cast<char>(c);
    else if (c < 0x20 || c == 0x7f) {
      char tmp[8];
      std::snprintf(tmp, sizeof tmp, "\\u%04x", c);
      out += tmp;
    } else
      out += static_cast<char>(c);
  }
  return out;
}

std::string vec(const Vec3& v, int precision) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

const std::string* property(const Metadata& md, const std::string& key) {
  for (const auto& [k, v] : md.properties)
    if (k == key) return &v;
  return nullptr;
}

// " (Frame Time 0.008333 in the file)": the header's own words beside the rate read.
std::string stated_rate(const Metadata& md) {
  if (const std::string* t = property(md, "frame time"))
    return " (the file states Frame Time " + printable(*t) + "; override with --opt fps=N)";
  if (const std::string* t = property(md, "frame rate source"))
    return " (" + printable(*t) + (*t == "--opt fps" ? "" : "; set with --opt fps=N") + ")";
  return "";
}

std::size_t marker_gaps(const Markers& markers) {
  std::size_t gaps = 0;
  for (const Vec3& p : markers.positions) gaps += std::isnan(p.x()) ? 1 : 0;
  return gaps;
}

// One file's description: text, or one line of JSON.
std::string describe(Context& context, const InfoSettings& s, const std::filesystem::path& file) {
  Timings& timings = context.timings;
  const OpenedInput input = open_input(context.registry, s.input, file);
  const Importer& importer = *input.importer;
  timings.input_bytes += input.source.bytes().size();
  timings.lap("open");
  Clip clip = context.registry.read(importer, input.source, input.importer_options, context.diagnostics);
  timings.lap("read (" + importer.info().name + ")",
              Timings::amount(input.source.bytes().size(), timings.since_lap(), clip.motion.frame_count()));
  const std::string name = file.string();
  const Skeleton& sk = clip.skeleton;
  const Motion& m = clip.motion;
  const Metadata& md = clip.metadata;
  int end_sites = 0, animated = 0;
  for (const Joint& j : sk.joints) {
    end_sites += j.end_site ? 1 : 0;
    animated += j.channels.empty() ? 0 : 1;
  }
  Bounds bounds = world_bounds(clip);
  timings.lap("bounds (FK of every frame)");
  auto groups = layout_groups(sk);
  const char* composition = "BVH (first channel outermost)";
  for (const Joint& j : sk.joints)
    if (j.composition == RotationComposition::first_innermost)
      composition = "Acclaim (first dof applied first, about each bone's axis frame)";
  std::ostringstream out;
  if (s.json) {
    out << std::setprecision(10) << "{\"file\":\"" << json_escape(name) << "\",\"format\":\"" << json_escape(importer.info().name)
        << "\",\"name\":\"" << json_escape(md.name) << "\",\"joints\":" << sk.size() << ",\"animated_joints\":" << animated
        << ",\"end_sites\":" << end_sites << ",\"frames\":" << m.frame_count() << ",\"frame_rate\":" << m.frame_rate
        << ",\"duration\":" << m.duration() << ",\"channels_per_frame\":" << sk.channel_count() << ",\"unit\":\""
        << json_escape(md.unit_name) << "\",\"metres_per_unit\":" << md.metres_per_unit
        << ",\"unit_guessed\":" << (md.unit_guessed ? "true" : "false") << ",\"up\":\"" << to_string(md.up)
        << "\",\"rest_height\":" << rest_height(sk, md.up);
    if (const std::string* t = property(md, "frame time")) out << ",\"stated_frame_time\":\"" << json_escape(*t) << "\"";
    if (const std::string* t = property(md, "frame rate source")) out << ",\"frame_rate_source\":\"" << json_escape(*t) << "\"";
    if (const std::string* t = property(md, "takes")) out << ",\"takes\":\"" << json_escape(*t) << "\"";
    if (!clip.markers.empty()) {
      out << ",\"markers\":[";
      for (std::size_t k = 0; k < clip.markers.count(); ++k) out << (k ? "," : "") << "\"" << json_escape(clip.markers.names[k]) << "\"";
      out << "],\"marker_gaps\":" << marker_gaps(clip.markers);
    }
    for (const char* key : {"analog channels", "events"})
      if (const std::string* t = property(md, key)) {
        std::string json_key = key;
        std::replace(json_key.begin(), json_key.end(), ' ', '_');
        out << ",\"" << json_key << "\":\"" << json_escape(*t) << "\"";
      }
    out << ",\"layout\":[";
    for (std::size_t g = 0; g < groups.size(); ++g)
      out << (g ? "," : "") << "{\"channels\":\"" << groups[g].first << "\",\"joints\":" << groups[g].second.size() << "}";
    out << "]";
    if (!bounds.empty())
      out << ",\"bounds\":{\"min\":[" << bounds.min.x() << "," << bounds.min.y() << "," << bounds.min.z() << "],\"max\":[" << bounds.max.x()
          << "," << bounds.max.y() << "," << bounds.max.z() << "]}";
    if (s.joints) {
      out << ",\"joint_list\":[";
      for (int j = 0; j < sk.size(); ++j) {
        const Joint& joint = sk[j];
        const Vec3& o = joint.offset;
        out << (j ? "," : "") << "{\"name\":\"" << json_escape(joint.name)
            << "\",\"parent\":" << (joint.parent < 0 ? std::string("null") : "\"" + json_escape(sk[joint.parent].name) + "\"")
            << ",\"offset\":[" << o.x() << "," << o.y() << "," << o.z() << "],\"channels\":\""
            << (joint.channels.empty() ? "" : layout_of(joint)) << "\"";
        if (joint.end_site)
          out << ",\"end_site\":[" << joint.end_site->x() << "," << joint.end_site->y() << "," << joint.end_site->z() << "]";
        out << "}";
      }
      out << "]";
    }
    out << "}\n";
  } else {
    // Names and texts from the file and its path are shown escaped: a hostile one must not
    // drive the terminal.
    out << "file:        " << printable(name) << "\n"
        << "format:      " << importer.info().name << (md.name.empty() ? "" : " (" + printable(md.name) + ")") << "\n";
    // Files that hold several animations (FBX takes) say which one was read.
    if (const std::string* takes = property(md, "takes"))
      out << "takes:       " << printable(*takes) << "; read: " << printable(*property(md, "take")) << " (choose with --opt take=NAME)\n";
    out << "joints:      " << sk.size() << " (" << animated << " animated, " << end_sites << " end sites)\n";
    // Optical captures (C3D) list their markers, how much of them was seen, what else they hold.
    if (!clip.markers.empty()) {
      std::vector<std::string> names;
      for (std::size_t k = 0; k < clip.markers.count() && k < 12; ++k) names.push_back(printable(clip.markers.names[k]));
      std::string list;
      for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
      if (clip.markers.count() > names.size()) list += ", ...";
      const std::size_t gaps = marker_gaps(clip.markers), samples = clip.markers.positions.size();
      out << "markers:     " << clip.markers.count() << " (" << list << "); " << gaps << " of " << samples << " samples missing"
          << (samples ? " (" + number_text(std::round(1000.0 * static_cast<double>(gaps) / static_cast<double>(samples)) / 10) + " %)" : "")
          << "\n";
    }
    if (const std::string* t = property(md, "analog channels")) out << "analog:      " << printable(*t) << "\n";
    if (const std::string* t = property(md, "events")) out << "events:      " << printable(*t) << "\n";
    out << "frames:      " << m.frame_count() << "\n"
        << "frame rate:  " << m.frame_rate << " fps" << stated_rate(md) << "\n"
        << std::fixed << std::setprecision(3) << "duration:    " << m.duration() << " s\n"
        << std::defaultfloat << std::setprecision(6) << "units:       " << printable(md.unit_name) << " (" << md.metres_per_unit
        << " m per unit" << (md.unit_guessed ? ", guessed from the standing height; set with --opt unit=..." : "") << ")\n"
        << "up axis:     " << to_string(md.up) << "\n";
    if (clip.has_skeleton())
      out << "rest height: " << rest_height(sk, md.up) << " units\n"
          << "channels:    " << sk.channel_count() << " per frame, " << composition << "\n";
    for (const auto& [layout, names] : groups) {
      out << "  " << std::setw(22) << std::left << layout << std::right << " x" << names.size();
      if (names.size() <= 3) {
        out << " (";
        for (std::size_t n = 0; n < names.size(); ++n) out << (n ? ", " : "") << printable(names[n]);
        out << ")";
      }
      out << "\n";
    }
    if (!bounds.empty())
      out << "bounds:      min " << vec(bounds.min, 3) << " max " << vec(bounds.max, 3) << " size " << vec(bounds.size(), 3) << " units\n";
    if (s.joints) {
      out << "joints (name, parent, offset, channels, end site):\n";
      for (const Joint& joint : sk.joints)
        out << "  " << printable(joint.name) << "  " << (joint.parent < 0 ? std::string("-") : printable(sk[joint.parent].name)) << "  "
            << vec(joint.offset, 4) << "  " << layout_of(joint) << (joint.end_site ? "  end " + vec(*joint.end_site, 4) : std::string())
            << "\n";
    }
  }
  timings.lap("describe");
  return out.str();
}

}  // namespace

Command add_info(CLI::App& parent, Context& context) {
  auto s = std::make_shared<InfoSettings>();
  CLI::App* app = parent.add_subcommand("info", "show joints, frames, frame rate, units, channels and bounds of a motion file");
  app->add_option("inputs", s->input.paths, "motion files, folders or quoted patterns ('mocap/**/*.bvh')")->required();
  add_input_options(*app, s->input);
  app->add_flag("--json", s->json, "one JSON object per file instead of text");
  app->add_flag("--joints", s->joints, "list every joint: name, parent, offset, channels, end site (what a retarget map needs)");
  return {app, [&context, s] {
            if (!names_many(s->input)) {
              std::cout << describe(context, *s, input_files(context, s->input)[0].path) << std::flush;
              context.timings.lap("print");
              return 0;
            }
            // Many files: each described or its error told, the rest go on; the worst status.
            int status = 0;
            bool first = true;
            auto told = [&](const Error& e) {
              std::cerr << "mtk: " << e.what() << "\n";
              status = std::max(status, exit_status(e.code()));
            };
            for (const std::string& path : s->input.paths) {
              InputSpec one = s->input;
              one.paths = {path};
              std::vector<InputFile> named;
              try {
                named = input_files(context, one);
              } catch (const Error& e) {
                told(e);
              }
              for (const InputFile& file : named) {
                try {
                  const std::string text = describe(context, *s, file.path);
                  std::cout << (first || s->json ? "" : "\n") << text << std::flush;
                  first = false;
                } catch (const Error& e) {
                  told(e);
                }
              }
            }
            return status;
          }};
}

}  // namespace mtk::cli
