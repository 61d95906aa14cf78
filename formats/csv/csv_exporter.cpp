// CSV export: world joint positions per frame, optional local rotations, and a hierarchy
// table beside it. Layout (see docs/formats.md, "CSV layout"):
//   time,<Joint>.x,<Joint>.y,<Joint>.z,...[,<Joint>.<channel>... | ,<Joint>.qw,.qx,.qy,.qz...][,contact.<Joint>...]
//        [,marker.<Name>.x,.y,.z...]   (a marker's gap: three empty fields)
//   <stem>_hierarchy.csv: joint,parent,offset_x,offset_y,offset_z,channels,end_x,end_y,end_z
#include <mtk/detail/fixed_number.hpp>
#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/threads.hpp>
#include <mtk/units.hpp>

#include <algorithm>
#include <array>
#include <charconv>

namespace mtk::csv {
namespace {

// RFC 4180: quote a field holding a comma, a quote or a line break.
std::string field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// One CSV line after another into a text buffer, for the header and the hierarchy table;
// end() closes a line.
class Row {
 public:
  Row(detail::NumberText& text, int precision) : text_(text), precision_(precision) {}
  void text(const std::string& s) {
    separate();
    text_.put(s);
  }
  void number(double v) {
    separate();
    text_.number(v, precision_);
  }
  void end() {
    text_.put('\n');
    first_ = true;
  }

 private:
  void separate() {
    if (!first_) text_.put(',');
    first_ = false;
  }
  detail::NumberText& text_;
  int precision_;
  bool first_ = true;
};

void write_text(std::ostream& out, detail::NumberText& text) {
  const std::string_view bytes = text.view();
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  text.clear();
}

class CsvExporter final : public Exporter {
 public:
  CsvExporter()
      : Exporter(
            PluginInfo{"csv",
                       "world joint positions per frame as CSV (+ local rotations, + a hierarchy table)",
                       {"csv"},
                       {
                           {"rotations",
                            OptionType::choice,
                            "none",
                            "also write local rotations: Euler angles in degrees in each joint's channel order, or quaternions (w x y z)",
                            {"none", "euler", "quaternion"}},
                           {"hierarchy", OptionType::boolean, "true", "write <stem>_hierarchy.csv beside the output"},
                           {"unit", OptionType::string, "source", "length unit of positions and offsets: source, m, cm, mm, in"},
                           {"precision", OptionType::integer, "6", "decimal places (0-17)"},
                       },
                       true,
                       {"markers"}}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    const Skeleton& skeleton = clip.skeleton;
    const Motion& motion = clip.motion;
    const std::string rotations = context.options.get("rotations");
    long long precision = context.options.get_int("precision");
    if (precision < 0 || precision > 17) throw Error(ErrorCode::usage, "precision must be 0 to 17");
    const double scale = output_length_scale(clip.metadata.metres_per_unit, context.options.get("unit"));

    std::ostream& out = context.sink.stream();
    detail::NumberText header;
    Row row(header, static_cast<int>(precision));
    row.text("time");
    for (const Joint& j : skeleton.joints)
      for (const char* axis : {".x", ".y", ".z"}) row.text(field(j.name + axis));
    if (rotations == "euler") {
      for (const Joint& j : skeleton.joints)
        for (Channel c : j.channels)
          if (is_rotation(c)) row.text(field(j.name + "." + to_string(c)));
    } else if (rotations == "quaternion") {
      for (const Joint& j : skeleton.joints)
        for (const char* q : {".qw", ".qx", ".qy", ".qz"}) row.text(field(j.name + q));
    }
    for (const std::string& name : clip.contacts.joints) row.text(field("contact." + name));
    for (const std::string& name : clip.markers.names)
      for (const char* axis : {".x", ".y", ".z"}) row.text(field("marker." + name + axis));
    row.end();
    write_text(out, header);

    // Euler columns are solved per block, joint after joint, each continuing from its
    // previous frame (across blocks too).
    const auto joints = static_cast<std::size_t>(skeleton.size());
    const int frames = motion.frame_count();
    std::vector<std::size_t> angle_offset(joints, 0);  // into a frame's angle row
    std::size_t angles_per_frame = 0;
    if (rotations == "euler")
      for (std::size_t j = 0; j < joints; ++j) {
        angle_offset[j] = angles_per_frame;
        for (Channel c : skeleton.joints[j].channels) angles_per_frame += is_rotation(c) ? 1 : 0;
      }
    // Rows in blocks of frames, each block's rows formatted in parts on the thread budget
    // (world positions included), one buffer per part, written in order.
    constexpr int block = 4096;
    const std::size_t threads = std::max<std::size_t>(1, thread_budget());
    std::vector<detail::NumberText> texts(threads);
    std::vector<double> angles(static_cast<std::size_t>(std::min(frames, block)) * angles_per_frame);
    std::vector<std::array<double, 3>> previous(joints);
    double worst_residual = 0;
    for (int begin = 0; begin < frames; begin += block) {
      const int count = std::min(frames, begin + block) - begin;
      for (std::size_t j = 0; j < joints && angles_per_frame > 0; ++j) {
        const Joint& joint = skeleton.joints[j];
        const std::size_t n = (j + 1 < joints ? angle_offset[j + 1] : angles_per_frame) - angle_offset[j];
        if (n == 0) continue;
        std::array<double, 3> solved{};
        for (int f = begin; f < begin + count; ++f) {
          std::span<const double> near;
          if (f > 0) near = std::span<const double>(previous[j].data(), n);
          worst_residual = std::max(
              worst_residual, channel_values(joint, motion.rotation(f, static_cast<int>(j)), std::span<double>(solved.data(), n), near));
          previous[j] = solved;
          std::copy(solved.begin(), solved.begin() + static_cast<std::ptrdiff_t>(n),
                    angles.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(f - begin) * angles_per_frame + angle_offset[j]));
        }
      }
      // Threads pay off from some ten thousand joint-frames on.
      const std::size_t parts = std::clamp<std::size_t>(static_cast<std::size_t>(count) * joints / 10000, 1, threads);
      // A time, three coordinates per joint and the rotation columns, each "-123.456789,".
      const std::size_t bytes_per_frame =
          (1 + 3 * joints + 3 * clip.markers.count() + std::max<std::size_t>(angles_per_frame, 4 * joints)) * (precision + 6) + 1;
      detail::format_in_parts(texts, parts, begin, count, bytes_per_frame, [&](detail::NumberText& text, int from, int to) {
        // A frame's numbers gathered into one row, then written at once (write_fixed_row).
        const std::size_t numbers = 1 + 3 * joints + angles_per_frame + (rotations == "quaternion" ? 4 * joints : 0);
        std::vector<double> row(numbers);
        std::vector<Quat> world_rotations(joints);
        std::vector<Vec3> positions(joints);
        for (int f = from; f < to; ++f) {
          world_pose(skeleton, motion, f, world_rotations, positions);
          double* value = row.data();
          *value++ = f / motion.frame_rate;
          for (const Vec3& p : positions)
            for (int a = 0; a < 3; ++a) *value++ = p[a] * scale;
          for (std::size_t k = 0; k < angles_per_frame; ++k)
            *value++ = radians_to_degrees(angles[static_cast<std::size_t>(f - begin) * angles_per_frame + k]);
          if (rotations == "quaternion")
            for (const Quat& q : motion.frame_rotations(f)) {
              *value++ = q.w();
              *value++ = q.x();
              *value++ = q.y();
              *value++ = q.z();
            }
          text.numbers(row.data(), numbers, static_cast<int>(precision), ',');
          for (std::size_t k = 0; k < clip.contacts.joints.size(); ++k) text.put(clip.contacts.at(f, k) ? ",1" : ",0");
          for (std::size_t k = 0; k < clip.markers.count(); ++k) {
            text.put(',');
            if (!clip.markers.seen(f, k)) {
              text.put(",,");
              continue;
            }
            const Vec3 p = clip.markers.at(f, k) * scale;
            text.numbers(p.data(), 3, static_cast<int>(precision), ',');
          }
          text.put('\n');
        }
      });
      for (std::size_t part = 0; part < parts; ++part) write_text(out, texts[part]);
    }
    if (worst_residual > 1e-6)
      context.diagnostics.warning("some joints rotate beyond what their channels express; Euler columns are approximate (up to " +
                                  std::to_string(radians_to_degrees(worst_residual)) + " degrees off); use rotations=quaternion");

    if (context.options.get_bool("hierarchy") && clip.has_skeleton()) {
      std::filesystem::path main = context.sink.path();
      std::filesystem::path table = main.parent_path() / (main.stem().string() + "_hierarchy.csv");
      std::ostream& h = context.sink.sibling(table);
      detail::NumberText text;
      Row r(text, static_cast<int>(precision));
      for (const char* name : {"joint", "parent", "offset_x", "offset_y", "offset_z", "channels", "end_x", "end_y", "end_z"}) r.text(name);
      r.end();
      for (const Joint& j : skeleton.joints) {
        r.text(field(j.name));
        r.text(j.parent < 0 ? std::string() : field(skeleton[j.parent].name));
        for (int a = 0; a < 3; ++a) r.number(j.offset[a] * scale);
        std::string channels;
        for (Channel c : j.channels) channels += (channels.empty() ? "" : " ") + std::string(to_string(c));
        r.text(channels);
        if (j.end_site) {
          for (int a = 0; a < 3; ++a) r.number((*j.end_site)[a] * scale);
        } else {
          r.text("");
          r.text("");
          r.text("");
        }
        r.end();
      }
      write_text(h, text);
    }
    // A failed write is reported by the sink, with its reason.
  }
};

}  // namespace
}  // namespace mtk::csv

MTK_PLUGIN(csv, "1.0.0") { registry.add(std::make_shared<mtk::csv::CsvExporter>()); }
