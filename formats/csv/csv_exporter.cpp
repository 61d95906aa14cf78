// CSV export: world joint positions per frame, optional local rotations, and a hierarchy
// table beside it. Layout (see README "CSV layout"):
//   time,<Joint>.x,<Joint>.y,<Joint>.z,...[,<Joint>.<channel>... | ,<Joint>.qw,.qx,.qy,.qz...][,contact.<Joint>...]
//   <stem>_hierarchy.csv: joint,parent,offset_x,offset_y,offset_z,channels,end_x,end_y,end_z
#include <mtk/detail/fixed_number.hpp>
#include <mtk/fk.hpp>
#include <mtk/plugin/registry.hpp>
#include <mtk/units.hpp>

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

class Row {
 public:
  Row(std::ostream& out, int precision) : out_(out), precision_(precision) {}
  void text(const std::string& s) {
    separate();
    line_ += s;
  }
  void number(double v) {
    separate();
    char tmp[64];
    line_ += detail::fixed_number(v, precision_, tmp);
  }
  void end() {
    line_ += '\n';
    out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
    line_.clear();
    first_ = true;
  }

 private:
  void separate() {
    if (!first_) line_ += ',';
    first_ = false;
  }
  std::ostream& out_;
  int precision_;
  std::string line_;
  bool first_ = true;
};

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
                       }}) {}

  void write(const Clip& clip, const ExportContext& context) const override {
    const Skeleton& skeleton = clip.skeleton;
    const Motion& motion = clip.motion;
    const std::string rotations = context.options.get("rotations");
    long long precision = context.options.get_int("precision");
    if (precision < 0 || precision > 17) throw Error(ErrorCode::usage, "precision must be 0 to 17");
    const double scale = output_length_scale(clip.metadata.metres_per_unit, context.options.get("unit"));

    std::ostream& out = context.sink.stream();
    Row row(out, static_cast<int>(precision));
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
    row.end();

    const auto joints = static_cast<std::size_t>(skeleton.size());
    std::vector<Quat> world_rotations(joints);
    std::vector<Vec3> positions(joints);
    std::vector<std::array<double, 3>> previous(joints);
    double worst_residual = 0;
    for (int f = 0; f < motion.frame_count(); ++f) {
      world_pose(skeleton, motion, f, world_rotations, positions);
      row.number(f / motion.frame_rate);
      for (const Vec3& p : positions)
        for (int a = 0; a < 3; ++a) row.number(p[a] * scale);
      if (rotations == "euler") {
        for (std::size_t j = 0; j < joints; ++j) {
          const Joint& joint = skeleton.joints[j];
          std::size_t n = 0;
          for (Channel c : joint.channels) n += is_rotation(c) ? 1 : 0;
          if (n == 0) continue;
          std::array<double, 3> angles{};
          std::span<const double> near;
          if (f > 0) near = std::span<const double>(previous[j].data(), n);
          worst_residual = std::max(
              worst_residual, channel_values(joint, motion.rotation(f, static_cast<int>(j)), std::span<double>(angles.data(), n), near));
          previous[j] = angles;
          for (std::size_t a = 0; a < n; ++a) row.number(radians_to_degrees(angles[a]));
        }
      } else if (rotations == "quaternion") {
        for (const Quat& q : motion.frame_rotations(f)) {
          row.number(q.w());
          row.number(q.x());
          row.number(q.y());
          row.number(q.z());
        }
      }
      for (std::size_t k = 0; k < clip.contacts.joints.size(); ++k) row.text(clip.contacts.at(f, k) ? "1" : "0");
      row.end();
    }
    if (worst_residual > 1e-6)
      context.diagnostics.warning("some joints rotate beyond what their channels express; Euler columns are approximate (up to " +
                                  std::to_string(radians_to_degrees(worst_residual)) + " degrees off); use rotations=quaternion");

    if (context.options.get_bool("hierarchy")) {
      std::filesystem::path main = context.sink.path();
      std::filesystem::path table = main.parent_path() / (main.stem().string() + "_hierarchy.csv");
      std::ostream& h = context.sink.sibling(table);
      Row r(h, static_cast<int>(precision));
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
    }
    // A failed write is reported by the sink, with its reason.
  }
};

}  // namespace
}  // namespace mtk::csv

MTK_PLUGIN(csv, "1.0.0") { registry.add(std::make_shared<mtk::csv::CsvExporter>()); }
