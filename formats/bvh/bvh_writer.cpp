#include "bvh.hpp"

#include <mtk/detail/fixed_number.hpp>
#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>
#include <mtk/threads.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <memory>

namespace mtk::bvh {

namespace {

// What one joint writes: its position channels and its rotation axes (outermost first).
struct JointLayout {
  std::vector<Channel> positions;
  std::vector<Axis> rotations;
};

const char* channel_name(Channel c) {
  switch (c) {
    case Channel::tx:
      return "Xposition";
    case Channel::ty:
      return "Yposition";
    case Channel::tz:
      return "Zposition";
    case Channel::rx:
      return "Xrotation";
    case Channel::ry:
      return "Yrotation";
    case Channel::rz:
      return "Zrotation";
    default:
      return "?";
  }
}

Channel rotation_channel(Axis a) { return a == Axis::x ? Channel::rx : a == Axis::y ? Channel::ry : Channel::rz; }

std::vector<Axis> parse_order(const std::string& order) {
  std::vector<Axis> axes;
  for (char c : order) axes.push_back(c == 'X' ? Axis::x : c == 'Y' ? Axis::y : Axis::z);
  return axes;
}

// Completes a list of distinct axes to all three, missing ones innermost.
std::vector<Axis> complete_axes(std::vector<Axis> axes) {
  for (Axis a : {Axis::z, Axis::y, Axis::x})
    if (std::find(axes.begin(), axes.end(), a) == axes.end()) axes.push_back(a);
  return axes;
}

// The source layout where it can represent the motion exactly; otherwise the nearest
// layout that can (missing axes added), so no export silently loses motion.
std::vector<JointLayout> plan_layout(const Clip& clip, const WriteSettings& settings, Diagnostics& diagnostics) {
  const Skeleton& skeleton = clip.skeleton;
  const Motion& motion = clip.motion;
  std::vector<JointLayout> layout(static_cast<std::size_t>(skeleton.size()));
  for (int j = 0; j < skeleton.size(); ++j) {
    const Joint& joint = skeleton[j];
    JointLayout& out = layout[static_cast<std::size_t>(j)];
    // Translation: the joint's own position channels, and all three if its track moves on
    // an axis that has none.
    for (Channel c : joint.channels)
      if (is_translation(c)) out.positions.push_back(c);
    int track = motion.track_of(j);
    if (track >= 0) {
      bool moves_elsewhere = false;
      for (int a = 0; a < 3 && !moves_elsewhere; ++a) {
        Channel c = static_cast<Channel>(static_cast<int>(Channel::tx) + a);
        if (std::find(out.positions.begin(), out.positions.end(), c) != out.positions.end()) continue;
        for (int f = 0; f < motion.frame_count(); ++f)
          if (std::abs(motion.translation(f, track)[a] - joint.offset[a]) > 1e-9 * (1 + std::abs(joint.offset[a]))) {
            moves_elsewhere = true;
            break;
          }
      }
      if (moves_elsewhere) out.positions = {Channel::tx, Channel::ty, Channel::tz};
    }
    // Rotation.
    const bool bvh_like =
        joint.composition == RotationComposition::first_outermost && joint.channel_frame.coeffs() == Quat::Identity().coeffs();
    if (settings.rotation_order != "source") {
      out.rotations = parse_order(settings.rotation_order);
    } else if (bvh_like) {
      out.rotations = skeleton.rotation_axes(j);
      if (out.rotations.size() < 3) {
        double worst = 0;
        std::vector<double> angles(out.rotations.size());
        for (int f = 0; f < motion.frame_count() && !out.rotations.empty(); ++f)
          worst = std::max(worst, decompose_rotation(motion.rotation(f, j), out.rotations, angles));
        if (out.rotations.empty())
          for (int f = 0; f < motion.frame_count(); ++f)
            worst = std::max(worst, rotation_distance(motion.rotation(f, j), Quat::Identity()));
        if (worst > 1e-9) {
          out.rotations = complete_axes(out.rotations);
          diagnostics.warning("joint '" + joint.name + "': its channels cannot hold its rotations; writing three rotation channels");
        }
      }
    } else {
      // Acclaim-style channels (another composition or a channel frame) have no BVH
      // equivalent; write all three axes in the order the source applies them.
      out.rotations = complete_axes(skeleton.rotation_axes(j));
    }
  }
  return layout;
}

class Writer {
 public:
  Writer(std::ostream& out, int precision) : out_(out), precision_(precision) { buffer_.reserve(1 << 16); }
  ~Writer() { flush(); }

  void text(std::string_view s) {
    buffer_.append(s);
    if (buffer_.size() > (1 << 16)) flush();
  }
  void number(double v) {
    char tmp[64];
    buffer_.append(detail::fixed_number(v, precision_, tmp));
    if (buffer_.size() > (1 << 16)) flush();
  }
  void indent(int depth) { buffer_.append(static_cast<std::size_t>(depth), '\t'); }

  // Large text goes to the stream directly, after what is buffered: no second copy.
  void large_text(std::string_view s) {
    flush();
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  void flush() {
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }

 private:
  std::ostream& out_;
  int precision_;
  std::string buffer_;
};

void write_offset(Writer& w, const Vec3& v, int depth) {
  w.indent(depth);
  w.text("OFFSET ");
  for (int a = 0; a < 3; ++a) {
    if (a) w.text(" ");
    w.number(v[a]);
  }
  w.text("\n");
}

// A joint name as a BVH line can hold it: the rest of a ROOT/JOINT line, read up to its
// end with the blanks around it trimmed and a final '{' taken as the opening brace.
std::string bvh_name(const std::string& name) {
  std::string out = replace_control_characters(name);
  const std::size_t first = out.find_first_not_of(' ');
  out = first == std::string::npos ? std::string() : out.substr(first, out.find_last_not_of(' ') - first + 1);
  if (!out.empty() && out.back() == '{') out.back() = '_';
  if (out.size() > max_joint_name_bytes - 16) {  // room for a "_N" that keeps it unique
    std::size_t cut = max_joint_name_bytes - 16;
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xc0) == 0x80) --cut;  // not inside a UTF-8 character
    out.resize(cut);
  }
  return out;
}

void write_joint(Writer& w, const Skeleton& skeleton, const std::vector<std::string>& names, const std::vector<JointLayout>& layout,
                 const std::vector<std::vector<int>>& children, int j, int depth) {
  const Joint& joint = skeleton[j];
  const JointLayout& l = layout[static_cast<std::size_t>(j)];
  w.indent(depth);
  w.text(joint.parent < 0 ? "ROOT " : "JOINT ");
  w.text(names[static_cast<std::size_t>(j)]);
  w.text("\n");
  w.indent(depth);
  w.text("{\n");
  write_offset(w, joint.offset, depth + 1);
  w.indent(depth + 1);
  w.text("CHANNELS ");
  w.text(std::to_string(l.positions.size() + l.rotations.size()));
  for (Channel c : l.positions) {
    w.text(" ");
    w.text(channel_name(c));
  }
  for (Axis a : l.rotations) {
    w.text(" ");
    w.text(channel_name(rotation_channel(a)));
  }
  w.text("\n");
  for (int child : children[static_cast<std::size_t>(j)]) write_joint(w, skeleton, names, layout, children, child, depth + 1);
  if (joint.end_site) {
    w.indent(depth + 1);
    w.text("End Site\n");
    w.indent(depth + 1);
    w.text("{\n");
    write_offset(w, *joint.end_site, depth + 2);
    w.indent(depth + 1);
    w.text("}\n");
  }
  w.indent(depth);
  w.text("}\n");
}

}  // namespace

void write(const Clip& clip, std::ostream& out, const WriteSettings& settings, Diagnostics& diagnostics) {
  const Skeleton& skeleton = clip.skeleton;
  const Motion& motion = clip.motion;
  std::vector<JointLayout> layout = plan_layout(clip, settings, diagnostics);
  std::vector<std::string> changed;
  const std::vector<std::string> names = writable_names(skeleton, bvh_name, &changed);
  warn_renamed(changed, "BVH", diagnostics);
  std::vector<std::vector<int>> children(static_cast<std::size_t>(skeleton.size()));
  for (int j = 0; j < skeleton.size(); ++j)
    if (skeleton[j].parent >= 0) children[static_cast<std::size_t>(skeleton[j].parent)].push_back(j);

  Writer w(out, settings.precision);
  w.text("HIERARCHY\n");
  for (int j = 0; j < skeleton.size(); ++j)
    if (skeleton[j].parent < 0) write_joint(w, skeleton, names, layout, children, j, 0);

  // Values go out in hierarchy (depth-first) order, which is how the file lists joints.
  std::vector<int> order;
  std::vector<int> stack;
  for (int j = skeleton.size() - 1; j >= 0; --j)
    if (skeleton[j].parent < 0) stack.push_back(j);
  while (!stack.empty()) {
    int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    const auto& c = children[static_cast<std::size_t>(j)];
    for (auto it = c.rbegin(); it != c.rend(); ++it) stack.push_back(*it);
  }

  w.text("MOTION\nFrames: ");
  w.text(std::to_string(motion.frame_count()));
  w.text("\nFrame Time: ");
  {
    char tmp[64];
    auto [p, ec] = std::to_chars(tmp, tmp + sizeof tmp, 1.0 / motion.frame_rate, std::chars_format::general, 10);
    (void)ec;
    w.text(std::string_view(tmp, static_cast<std::size_t>(p - tmp)));
  }
  w.text("\n");

  // Frames go out in blocks. Per block the joints' angles are solved on the thread budget,
  // each joint continuing from its previous frame's angles (so every curve stays
  // continuous, as when solved in one pass), then the block's rows are formatted in
  // parts, one buffer each, and written in order: the same bytes as one thread writes.
  const int frames = motion.frame_count(), joints = skeleton.size();
  constexpr int block = 4096;
  std::vector<std::size_t> angle_offset(static_cast<std::size_t>(joints), 0);  // into a frame's angle row
  std::size_t angles_per_frame = 0;
  for (int j = 0; j < joints; ++j) {
    angle_offset[static_cast<std::size_t>(j)] = angles_per_frame;
    angles_per_frame += layout[static_cast<std::size_t>(j)].rotations.size();
  }
  std::size_t values_per_frame = 0;
  for (const JointLayout& l : layout) values_per_frame += l.positions.size() + l.rotations.size();
  // Joint-major (each joint's block of angles contiguous), so threads solving different
  // joints never write the same cache line.
  const auto capacity = static_cast<std::size_t>(std::min(frames, block));
  // Every value is solved before it is read: no zeroing of what can be megabytes.
  const auto angles_buffer = std::make_unique_for_overwrite<double[]>(capacity * angles_per_frame);
  double* const angles = angles_buffer.get();
  std::vector<std::array<double, 3>> previous(static_cast<std::size_t>(joints));
  std::vector<unsigned char> have_previous(static_cast<std::size_t>(joints), 0);  // one byte each: threads set their own joints'
  std::vector<int> track_of(static_cast<std::size_t>(joints));
  for (int j = 0; j < joints; ++j) track_of[static_cast<std::size_t>(j)] = motion.track_of(j);
  const std::size_t threads = std::max<std::size_t>(1, thread_budget());
  std::vector<detail::NumberText> texts(threads);
  // "-123.456789 " per value: sign, three digits, the point, the decimals, a space.
  const std::size_t bytes_per_frame =
      static_cast<std::size_t>(skeleton.channel_count()) * static_cast<std::size_t>(settings.precision + 6) + 1;
  for (int begin = 0; begin < frames; begin += block) {
    const int end = std::min(frames, begin + block), count = end - begin;
    // Threads pay off from some ten thousand joint-frames on.
    const std::size_t parts =
        std::clamp<std::size_t>(static_cast<std::size_t>(count) * static_cast<std::size_t>(joints) / 10000, 1, threads);
    run_parts(std::min<std::size_t>(parts, static_cast<std::size_t>(std::max(joints, 1))), [&](std::size_t part) {
      const std::size_t used = std::min<std::size_t>(parts, static_cast<std::size_t>(std::max(joints, 1)));
      // Three-axis joints, the usual case: the part's curves of the block solved together
      // (vectorised, their continuity interleaved), after the loop.
      std::vector<EulerTrack> tracks;
      std::vector<std::size_t> track_joints;
      for (int j = static_cast<int>(part); j < joints; j += static_cast<int>(used)) {
        const auto u = static_cast<std::size_t>(j);
        const std::size_t n = layout[u].rotations.size();
        if (n == 0) continue;
        double* joint_angles = angles + angle_offset[u] * capacity;
        const auto& axes = layout[u].rotations;
        const bool whole_track = n == 3 && axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2];
        if (whole_track) {
          std::span<const double> near;
          if (have_previous[u]) near = std::span<const double>(previous[u].data(), 3);
          tracks.push_back(EulerTrack{&motion.rotation(begin, j),
                                      static_cast<std::size_t>(count),
                                      static_cast<std::size_t>(joints),
                                      {axes[0], axes[1], axes[2]},
                                      std::span<double>(joint_angles, 3 * static_cast<std::size_t>(count)),
                                      near});
          track_joints.push_back(u);
        } else {
          std::array<double, 3> last = previous[u];
          bool have_last = have_previous[u] != 0;
          for (int f = begin; f < end; ++f) {
            std::span<double> out_angles(joint_angles + static_cast<std::size_t>(f - begin) * n, n);
            std::span<const double> near;
            if (have_last) near = std::span<const double>(last.data(), n);
            decompose_rotation(motion.rotation(f, j), axes, out_angles, near);
            std::copy(out_angles.begin(), out_angles.end(), last.begin());
            have_last = true;
          }
          previous[u] = last;
          have_previous[u] = 1;
        }
      }
      decompose_rotation_tracks(tracks);
      for (std::size_t t = 0; t < tracks.size(); ++t) {
        const std::size_t u = track_joints[t];
        const double* last = tracks[t].radians.data() + 3 * (count - 1);
        std::copy(last, last + 3, previous[u].begin());
        have_previous[u] = 1;
      }
    });
    detail::format_in_parts(texts, parts, begin, count, bytes_per_frame, [&](detail::NumberText& text, int from, int to) {
      // A frame's values gathered into one row, then written at once (write_fixed_row).
      std::vector<double> row(values_per_frame);
      for (int f = from; f < to; ++f) {
        std::size_t values = 0;
        for (int j : order) {
          const auto u = static_cast<std::size_t>(j);
          const JointLayout& l = layout[u];
          if (!l.positions.empty()) {
            const int track = track_of[u];
            const Vec3 t = track >= 0 ? motion.translation(f, track) : skeleton[j].offset;
            for (Channel c : l.positions) row[values++] = t[static_cast<int>(channel_axis(c))];
          }
          const double* joint_angles = angles + angle_offset[u] * capacity + static_cast<std::size_t>(f - begin) * l.rotations.size();
          for (std::size_t a = 0; a < l.rotations.size(); ++a) row[values++] = radians_to_degrees(joint_angles[a]);
        }
        text.numbers(row.data(), values, settings.precision, ' ');
        text.put('\n');
      }
    });
    for (std::size_t part = 0; part < parts; ++part) w.large_text(texts[part].view());
  }
  w.flush();  // a failed write is reported by the sink, with its reason
}

}  // namespace mtk::bvh
