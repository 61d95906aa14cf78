#include "asf_amc.hpp"

#include <mtk/detail/text_scanner.hpp>
#include <mtk/units.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <unordered_map>

namespace mtk::asf_amc {

namespace {

constexpr std::size_t max_name_length = max_joint_name_bytes;
constexpr int max_depth = max_skeleton_depth;

struct Bone {
  std::string name;
  int line = 0;
  Vec3 direction = Vec3::Zero();
  double length = 0;
  Vec3 axis_angles = Vec3::Zero();  // x, y, z values of `axis`, in radians
  std::string axis_order = "XYZ";
  std::vector<Channel> dofs;
  bool has_direction = false, has_length = false;
};

bool parse_dof(std::string_view w, Channel& out) {
  static const std::pair<const char*, Channel> names[] = {
      {"rx", Channel::rx}, {"ry", Channel::ry}, {"rz", Channel::rz},    {"tx", Channel::tx},
      {"ty", Channel::ty}, {"tz", Channel::tz}, {"l", Channel::length},
  };
  std::string lower(w);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [name, channel] : names)
    if (lower == name) {
      out = channel;
      return true;
    }
  return false;
}

bool valid_axis_order(std::string_view order) {
  if (order.size() != 3) return false;
  std::string upper(order);
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return std::is_permutation(upper.begin(), upper.end(), "XYZ");
}

// C for "axis a b c ORDER": the rotations about X, Y, Z by a, b, c, the first letter of
// ORDER applied first (XYZ: C = Rz(c) Ry(b) Rx(a)).
Quat axis_frame(const Vec3& angles, std::string_view order) {
  Quat q = Quat::Identity();
  for (char letter : order) {
    int a = std::toupper(static_cast<unsigned char>(letter)) - 'X';
    q = axis_rotation(static_cast<Axis>(a), angles[a]) * q;
  }
  return q;
}

class AsfParser {
 public:
  AsfParser(const InputSource& source, Diagnostics& diagnostics)
      : in_(source.bytes(), source.name()), source_(source), diagnostics_(diagnostics) {}

  Skeleton parse() {
    out_.file = source_.name();
    bool any_section = false;
    while (next_content_line()) {
      const char* at = in_.position();
      std::string_view keyword = in_.word_in_line();
      if (keyword.empty() || keyword[0] != ':')
        in_.fail_at(at, "expected a section keyword such as :bonedata, found '" + std::string(keyword) + "'");
      any_section = true;
      if (keyword == ":version") {
        in_.rest_of_line();
        in_.next_line();
      } else if (keyword == ":name") {
        out_.name = std::string(in_.rest_of_line());
        in_.next_line();
      } else if (keyword == ":units") {
        in_.expect_line_end(":units");
        units();
      } else if (keyword == ":documentation") {
        in_.rest_of_line();
        in_.next_line();
        documentation();
      } else if (keyword == ":root") {
        if (seen_root_) in_.fail_at(at, "second :root section (the first is on line " + std::to_string(root_line_) + ")");
        in_.expect_line_end(":root");
        root();
      } else if (keyword == ":bonedata") {
        in_.expect_line_end(":bonedata");
        bonedata();
      } else if (keyword == ":hierarchy") {
        in_.expect_line_end(":hierarchy");
        hierarchy();
      } else {
        diagnostics_.warning(in_.location_at(at).to_string() + ": unknown section " + std::string(keyword) + " skipped");
        in_.next_line();
        skip_section();
      }
    }
    if (!any_section) in_.fail(source_.bytes().empty() ? "empty file (expected an ASF skeleton)" : "no ASF sections found");
    if (!seen_root_) throw Error(ErrorCode::bad_input, "no :root section", SourceLocation{source_.name(), 0, 0});
    if (!seen_hierarchy_)
      throw Error(ErrorCode::bad_input, "no :hierarchy section: cannot tell how bones connect", SourceLocation{source_.name(), 0, 0});
    build();
    return std::move(out_);
  }

 private:
  // Skips blank and comment lines; false at the end of the file. Stops at the start of
  // the next line with content.
  bool next_content_line() {
    for (;;) {
      in_.skip_space();
      if (in_.at_end()) return false;
      if (in_.peek() != '#') return true;
      in_.next_line();
    }
  }
  bool at_section_start() { return next_content_line() && in_.peek() == ':'; }
  void skip_section() {
    while (next_content_line() && in_.peek() != ':') in_.next_line();
  }

  double angle(double value) const { return out_.degrees ? degrees_to_radians(value) : value; }

  Vec3 three_numbers(const char* what) {
    Vec3 v;
    for (int a = 0; a < 3; ++a) v[a] = in_.number_in_line(what);
    return v;
  }

  void units() {
    while (next_content_line() && in_.peek() != ':') {
      const char* at = in_.position();
      std::string_view key = in_.word_in_line();
      if (key == "length") {
        // Acclaim's number ((1/N) inch) or, as some exporters write, a unit's name.
        const char* value_at = (in_.skip_blank(), in_.position());
        static const std::pair<const char*, double> named[] = {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}};
        const std::string_view word = in_.peek_word();
        const auto* unit = std::find_if(std::begin(named), std::end(named), [&](const auto& u) { return word == u.first; });
        if (unit != std::end(named)) {
          in_.word_in_line();
          out_.stated_metres_per_unit = unit->second;
          out_.stated_unit_name = unit->first;
        } else {
          out_.length_multiplier = in_.number_in_line("length unit (a number, or m, cm, mm, in)");
          if (!(out_.length_multiplier > 0)) in_.fail_at(value_at, "length unit must be positive");
          out_.stated_metres_per_unit = 0;
        }
      } else if (key == "angle") {
        const char* value_at = (in_.skip_blank(), in_.position());
        std::string_view v = in_.word_in_line();
        if (v == "deg")
          out_.degrees = true;
        else if (v == "rad")
          out_.degrees = false;
        else
          in_.fail_at(value_at, "angle unit must be deg or rad, found '" + std::string(v) + "'");
        if (seen_bonedata_ || seen_root_) angle_unit_late_ = true;
      } else if (key == "mass") {
        in_.word_in_line();  // a number or a unit name (kg): mtk keeps no masses
      } else {
        diagnostics_.warning(in_.location_at(at).to_string() + ": unknown unit '" + std::string(key) + "' ignored");
        in_.rest_of_line();
      }
      in_.expect_line_end("the unit");
    }
    if (angle_unit_late_) in_.fail(":units angle must come before :root and :bonedata");
  }

  void documentation() {
    while (next_content_line() && in_.peek() != ':') {
      std::string_view text = in_.rest_of_line();
      out_.documentation += std::string(text) + "\n";
      in_.next_line();
    }
  }

  void root() {
    seen_root_ = true;
    root_line_ = in_.line();
    while (next_content_line() && in_.peek() != ':') {
      const char* at = in_.position();
      std::string_view key = in_.word_in_line();
      if (key == "order") {
        root_order_ = channel_list(false);
      } else if (key == "axis") {
        in_.skip_blank();
        const char* word_at = in_.position();
        std::string_view order = in_.word_in_line();
        if (!valid_axis_order(order))
          in_.fail_at(word_at, "root axis order must be a permutation of XYZ, found '" + std::string(order) + "'");
        root_axis_order_ = std::string(order);
      } else if (key == "position") {
        root_position_ = three_numbers("root position");
      } else if (key == "orientation") {
        Vec3 v = three_numbers("root orientation");
        root_orientation_ = Vec3(angle(v.x()), angle(v.y()), angle(v.z()));
      } else {
        in_.fail_at(at, "unknown :root field '" + std::string(key) + "' (order, axis, position, orientation)");
      }
      in_.expect_line_end("the :root field");
    }
  }

  // The rest of the line as channels: a bone's `dof` list (with `l`) or the root's `order`.
  std::vector<Channel> channel_list(bool bone) {
    std::vector<Channel> out;
    const char* what = bone ? "dof" : "root channel";
    for (;;) {
      in_.skip_blank();
      const char* word_at = in_.position();
      std::string_view w = in_.word_in_line();
      if (w.empty()) return out;
      Channel c;
      if (!parse_dof(w, c) || (!bone && c == Channel::length))
        in_.fail_at(word_at,
                    "unknown " + std::string(what) + " '" + std::string(w) + (bone ? "' (rx ry rz tx ty tz l)" : "' (TX TY TZ RX RY RZ)"));
      if (std::find(out.begin(), out.end(), c) != out.end())
        in_.fail_at(word_at, std::string(what) + " '" + std::string(w) + "' listed twice");
      out.push_back(c);
    }
  }

  // "(min max)" pairs, one per dof, possibly spread over lines; "inf" is allowed.
  void limits(std::size_t count) {
    for (std::size_t n = 0; n < count; ++n) {
      in_.skip_space();
      const char* at = in_.position();
      const int line = in_.line();
      std::string text;
      for (;;) {
        std::string_view w = in_.word();
        if (w.empty()) in_.fail("file ends inside limits");
        text += std::string(w) + " ";
        if (w.find(')') != std::string_view::npos) break;
        if (text.size() > 256) break;
      }
      std::size_t open = text.find('('), close = text.find(')');
      auto fail = [&] {
        throw Error(ErrorCode::bad_input, "expected a limit pair such as (-10.0 170.0), found '" + text.substr(0, text.size() - 1) + "'",
                    SourceLocation{source_.name(), line, static_cast<int>(at - line_start(at)) + 1});
      };
      if (open == std::string::npos || close == std::string::npos || close < open) fail();
      std::string inner = text.substr(open + 1, close - open - 1);
      int values = 0;
      std::size_t p = 0;
      while (p < inner.size()) {
        while (p < inner.size() && TextScanner::is_space(inner[p])) ++p;
        if (p >= inner.size()) break;
        std::size_t q = p;
        while (q < inner.size() && !TextScanner::is_space(inner[q])) ++q;
        std::string token = inner.substr(p, q - p);
        double v;
        auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
        bool inf = token == "inf" || token == "-inf" || token == "+inf";
        if (!inf && (ec != std::errc() || end != token.data() + token.size() || std::isnan(v))) fail();
        ++values;
        p = q;
      }
      if (values != 2) fail();
    }
  }
  const char* line_start(const char* p) const {
    const char* begin = source_.bytes().data();
    while (p > begin && p[-1] != '\n') --p;
    return p;
  }

  void bonedata() {
    seen_bonedata_ = true;
    while (next_content_line() && in_.peek() != ':') {
      Bone bone;
      bone.line = in_.line();
      in_.expect_word("begin");
      in_.expect_line_end("begin");
      for (;;) {
        if (!next_content_line()) in_.fail("file ends inside a bone (missing 'end')");
        const char* at = in_.position();
        std::string_view key = in_.word_in_line();
        if (key == "end") {
          in_.expect_line_end("end");
          break;
        }
        if (key == "id") {
          in_.rest_of_line();
        } else if (key == "name") {
          const char* name_at = (in_.skip_blank(), in_.position());
          std::string_view name = in_.word_in_line();
          if (name.empty()) in_.fail("expected a bone name");
          if (name.size() > max_name_length) in_.fail_at(name_at, "bone name longer than " + std::to_string(max_name_length) + " bytes");
          if (name == "root") in_.fail_at(name_at, "a bone cannot be called 'root' (the name of the :root)");
          if (bone_index_.count(std::string(name))) in_.fail_at(name_at, "bone '" + std::string(name) + "' defined twice");
          bone.name = std::string(name);
        } else if (key == "direction") {
          bone.direction = three_numbers("direction");
          bone.has_direction = true;
        } else if (key == "length") {
          bone.length = in_.number_in_line("length");
          if (bone.length < 0) in_.fail_at(at, "bone length must not be negative");
          bone.has_length = true;
        } else if (key == "axis") {
          Vec3 v = three_numbers("axis angle");
          bone.axis_angles = Vec3(angle(v.x()), angle(v.y()), angle(v.z()));
          in_.skip_blank();
          const char* order_at = in_.position();
          std::string_view order = in_.word_in_line();
          if (order.empty()) order = "XYZ";
          if (!valid_axis_order(order))
            in_.fail_at(order_at, "axis order must be a permutation of XYZ, found '" + std::string(order) + "'");
          bone.axis_order = std::string(order);
        } else if (key == "dof") {
          bone.dofs = channel_list(true);
        } else if (key == "limits") {
          if (bone.dofs.empty()) in_.fail_at(at, "limits given for a bone without dof");
          limits(bone.dofs.size());
          continue;  // limits() already moved past its lines
        } else if (key == "bodymass" || key == "cofmass") {
          in_.rest_of_line();
        } else {
          in_.fail_at(at, "unknown bone field '" + std::string(key) + "'");
        }
        in_.expect_line_end("the bone field");
      }
      if (bone.name.empty()) throw Error(ErrorCode::bad_input, "bone without a name", SourceLocation{source_.name(), bone.line, 0});
      if (!bone.has_direction || !bone.has_length)
        throw Error(ErrorCode::bad_input, "bone '" + bone.name + "' needs a direction and a length",
                    SourceLocation{source_.name(), bone.line, 0});
      bone_index_[bone.name] = static_cast<int>(bones_.size());
      bones_.push_back(std::move(bone));
    }
  }

  void hierarchy() {
    seen_hierarchy_ = true;
    if (!next_content_line()) in_.fail("file ends in :hierarchy (expected begin)");
    in_.expect_word("begin");
    in_.expect_line_end("begin");
    parent_.assign(bones_.size(), -2);        // -2: none yet, -1: the root
    children_.assign(bones_.size() + 1, {});  // index bones_.size() is the root
    const int root = static_cast<int>(bones_.size());
    for (;;) {
      if (!next_content_line()) in_.fail("file ends in :hierarchy (missing 'end')");
      const char* at = in_.position();
      std::string_view parent_name = in_.word_in_line();
      if (parent_name == "end") {
        in_.expect_line_end("end");
        break;
      }
      int parent = lookup(parent_name, at);
      int count = 0;
      for (;;) {
        in_.skip_blank();
        const char* child_at = in_.position();
        std::string_view child_name = in_.word_in_line();
        if (child_name.empty()) break;
        int child = lookup(child_name, child_at);
        if (child == root) in_.fail_at(child_at, "the root cannot be a child");
        if (child == parent) in_.fail_at(child_at, "bone '" + std::string(child_name) + "' cannot be its own parent");
        if (parent_[static_cast<std::size_t>(child)] != -2)
          in_.fail_at(child_at, "bone '" + std::string(child_name) + "' has a second parent");
        parent_[static_cast<std::size_t>(child)] = parent == root ? -1 : parent;
        children_[static_cast<std::size_t>(parent)].push_back(child);
        ++count;
      }
      if (count == 0) in_.fail_at(at, "hierarchy line names a parent without children");
      in_.next_line();
    }
  }

  int lookup(std::string_view name, const char* at) {
    if (name == "root") return static_cast<int>(bones_.size());
    auto it = bone_index_.find(std::string(name));
    if (it == bone_index_.end()) in_.fail_at(at, "unknown bone '" + std::string(name) + "' in :hierarchy");
    return it->second;
  }

  void build() {
    const int root = static_cast<int>(bones_.size());
    Joint root_joint;
    root_joint.name = "root";
    root_joint.offset = root_position_;
    root_joint.channels = root_order_;
    root_joint.composition = RotationComposition::first_innermost;
    root_joint.channel_frame = axis_frame(root_orientation_, root_axis_order_);
    out_.joints.joints.push_back(root_joint);
    out_.bone_vector.push_back(Vec3::Zero());
    // Depth-first from the root, children in the order :hierarchy lists them.
    struct Pending {
      int bone, parent_joint, depth;
    };
    std::vector<Pending> stack;
    for (auto it = children_[static_cast<std::size_t>(root)].rbegin(); it != children_[static_cast<std::size_t>(root)].rend(); ++it)
      stack.push_back({*it, 0, 1});
    std::vector<bool> placed(bones_.size(), false);
    while (!stack.empty()) {
      const auto [b, parent_joint, depth] = stack.back();
      stack.pop_back();
      const Bone& bone = bones_[static_cast<std::size_t>(b)];
      if (depth > max_depth)
        throw Error(ErrorCode::bad_input,
                    "hierarchy nested deeper than " + std::to_string(max_depth) + " levels (at bone '" + bone.name + "')",
                    SourceLocation{source_.name(), bone.line, 0});
      placed[static_cast<std::size_t>(b)] = true;
      Joint j;
      j.name = bone.name;
      j.parent = parent_joint;
      j.offset = out_.bone_vector[static_cast<std::size_t>(parent_joint)];
      j.channels = bone.dofs;
      j.composition = RotationComposition::first_innermost;
      j.channel_frame = axis_frame(bone.axis_angles, bone.axis_order);
      const auto& kids = children_[static_cast<std::size_t>(b)];
      Vec3 direction = bone.direction;
      // The spec makes direction a unit vector; exporters that write it unnormalised
      // mean the direction, with `length` the length.
      const double norm = direction.norm();
      if (norm > 0 && std::abs(norm - 1) > 1e-4) {
        direction /= norm;
        if (!warned_direction_)
          diagnostics_.warning(SourceLocation{source_.name(), bone.line, 0}.to_string() + ": direction of bone '" + bone.name +
                               "' has length " + std::to_string(norm) + ", not 1; normalised (and any other such bone)");
        warned_direction_ = true;
      }
      const Vec3 vector = direction * bone.length;
      if (kids.empty()) j.end_site = vector;
      const int index = out_.joints.size();
      out_.joints.joints.push_back(std::move(j));
      out_.bone_vector.push_back(vector);
      for (auto it = kids.rbegin(); it != kids.rend(); ++it) stack.push_back({*it, index, depth + 1});
    }
    for (std::size_t b = 0; b < bones_.size(); ++b) {
      if (placed[b]) continue;
      if (parent_[b] != -2)
        throw Error(ErrorCode::bad_input, "cycle in :hierarchy: bone '" + bones_[b].name + "' does not lead back to the root",
                    SourceLocation{source_.name(), bones_[b].line, 0});
      diagnostics_.warning(SourceLocation{source_.name(), bones_[b].line, 0}.to_string() + ": bone '" + bones_[b].name +
                           "' is not in :hierarchy; ignored");
    }
    // The rest pose ends up in the root's frame: root orientation applies to the whole body.
    (void)root_line_;
  }

  TextScanner in_;
  const InputSource& source_;
  Diagnostics& diagnostics_;
  Skeleton out_;
  std::vector<Bone> bones_;
  std::unordered_map<std::string, int> bone_index_;
  std::vector<int> parent_;
  std::vector<std::vector<int>> children_;
  std::vector<Channel> root_order_;
  std::string root_axis_order_ = "XYZ";
  Vec3 root_position_ = Vec3::Zero();
  Vec3 root_orientation_ = Vec3::Zero();
  int root_line_ = 0;
  bool seen_root_ = false, seen_bonedata_ = false, seen_hierarchy_ = false, angle_unit_late_ = false;
  bool warned_direction_ = false;
};

}  // namespace

Skeleton read_asf(const InputSource& source, Diagnostics& diagnostics) { return AsfParser(source, diagnostics).parse(); }

double metres_per_unit(const Skeleton& skeleton) {
  return skeleton.stated_metres_per_unit > 0 ? skeleton.stated_metres_per_unit : 0.0254 / skeleton.length_multiplier;
}

std::string unit_name(const Skeleton& skeleton) {
  if (skeleton.stated_metres_per_unit > 0) return skeleton.stated_unit_name;
  return skeleton.length_multiplier == 0.45 ? "cmu" : "(1/" + std::to_string(skeleton.length_multiplier) + ") in";
}

Clip skeleton_clip(const Skeleton& skeleton) {
  Clip clip;
  clip.skeleton = skeleton.joints;
  clip.motion = Motion(0, clip.skeleton.size(), 120.0, {});
  clip.metadata.name = skeleton.name;
  clip.metadata.metres_per_unit = metres_per_unit(skeleton);
  clip.metadata.unit_name = unit_name(skeleton);
  clip.metadata.up = UpAxis::y;
  if (!skeleton.documentation.empty()) clip.metadata.properties.push_back({"documentation", skeleton.documentation});
  return clip;
}

double cmu_frame_rate(const std::string& file_name) {
  // NN_MM.amc (any case of the extension)
  std::size_t underscore = file_name.find('_');
  std::size_t dot = file_name.rfind('.');
  if (underscore == std::string::npos || dot == std::string::npos || dot < underscore) return 0;
  auto all_digits = [](std::string_view s) {
    return !s.empty() && s.size() <= 3 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  std::string_view name(file_name);
  std::string_view subject = name.substr(0, underscore), trial = name.substr(underscore + 1, dot - underscore - 1);
  if (!all_digits(subject) || !all_digits(trial)) return 0;
  int s = std::stoi(std::string(subject)), t = std::stoi(std::string(trial));
  // From CMU's trial index: these subjects were captured at 60 fps, and trial 136_19.
  static const int sixty[] = {33, 34, 42, 60, 61, 62, 74, 75, 77, 79, 80, 87, 88, 89};
  if (std::find(std::begin(sixty), std::end(sixty), s) != std::end(sixty) || (s == 136 && t == 19)) return 60;
  return 120;
}

}  // namespace mtk::asf_amc
