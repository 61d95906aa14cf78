#include "bvh.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/detail/text_chunks.hpp>
#include <mtk/detail/text_scanner.hpp>
#include <mtk/fk.hpp>
#include <mtk/units.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <unordered_set>

namespace mtk::bvh {

namespace {

// Deeper hierarchies than this are hostile or broken; real skeletons stay far below.
constexpr int max_depth = max_skeleton_depth;
constexpr std::size_t max_name_length = max_joint_name_bytes;

bool equal_ignoring_case(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

bool parse_channel(std::string_view word, Channel& out) {
  static const std::pair<const char*, Channel> names[] = {
      {"Xposition", Channel::tx}, {"Yposition", Channel::ty}, {"Zposition", Channel::tz},
      {"Xrotation", Channel::rx}, {"Yrotation", Channel::ry}, {"Zrotation", Channel::rz},
  };
  for (const auto& [name, channel] : names)
    if (equal_ignoring_case(word, name)) {
      out = channel;
      return true;
    }
  return false;
}

class HierarchyParser {
 public:
  HierarchyParser(TextScanner& in, Diagnostics& diagnostics) : in_(in), diagnostics_(diagnostics) {}

  Skeleton parse() {
    in_.expect_word("HIERARCHY");
    in_.expect_line_end("HIERARCHY");
    for (;;) {
      in_.skip_space();
      const char* at = in_.position();
      std::string_view w = in_.peek_word();
      if (w == "ROOT") {
        in_.word();
        joint(-1, 0);
      } else if (w == "MOTION") {
        break;
      } else if (in_.at_end()) {
        in_.fail("file ends inside the HIERARCHY section (expected ROOT or MOTION)");
      } else {
        in_.fail_at(at, "expected ROOT or MOTION, found '" + std::string(w) + "'");
      }
    }
    if (skeleton_.joints.empty()) in_.fail("HIERARCHY has no ROOT joint");
    return std::move(skeleton_);
  }

 private:
  // The name after ROOT/JOINT: the rest of the line, which may hold spaces, colons or an
  // opening brace some writers put on the same line.
  std::string joint_name(bool& brace_on_line) {
    const char* at = in_.position();
    std::string_view rest = in_.rest_of_line();
    brace_on_line = false;
    if (!rest.empty() && rest.back() == '{') {
      brace_on_line = true;
      rest.remove_suffix(1);
      while (!rest.empty() && TextScanner::is_blank(rest.back())) rest.remove_suffix(1);
    }
    if (rest.empty()) in_.fail_at(at, "expected a joint name");
    if (rest.size() > max_name_length) in_.fail_at(at, "joint name longer than " + std::to_string(max_name_length) + " bytes");
    return std::string(rest);
  }

  void open_brace(bool brace_on_line) {
    if (brace_on_line) return;
    in_.skip_space();
    if (in_.at_end()) in_.fail("file ends inside the HIERARCHY section (expected '{')");
    if (in_.peek() != '{') in_.fail("expected '{', found '" + std::string(in_.peek_word()) + "'");
    in_.word();
  }

  Vec3 offset() {
    in_.expect_word("OFFSET");
    Vec3 v;
    for (int a = 0; a < 3; ++a) v[a] = in_.number_in_line("OFFSET value");
    in_.expect_line_end("OFFSET");
    return v;
  }

  void joint(int parent, int depth) {
    bool brace_on_line = false;
    Joint j;
    in_.skip_blank();
    const char* name_at = in_.position();
    j.name = joint_name(brace_on_line);
    if (!names_.insert(j.name).second) in_.fail_at(name_at, "joint name '" + j.name + "' used twice");
    j.parent = parent;
    open_brace(brace_on_line);
    j.offset = offset();
    in_.skip_space();
    if (in_.peek_word() == "CHANNELS") {
      in_.word();
      in_.skip_blank();
      const char* at = in_.position();
      long long n = in_.integer_in_line("channel count");
      if (n < 0 || n > 6) in_.fail_at(at, "channel count must be 0 to 6, found " + std::to_string(n));
      bool seen[7] = {};
      for (long long c = 0; c < n; ++c) {
        in_.skip_blank();
        const char* word_at = in_.position();
        std::string_view w = in_.word_in_line();
        if (w.empty()) in_.fail("CHANNELS declares " + std::to_string(n) + " channels but lists " + std::to_string(c));
        Channel channel;
        if (!parse_channel(w, channel)) in_.fail_at(word_at, "unknown channel '" + std::string(w) + "'");
        if (seen[static_cast<int>(channel)]) in_.fail_at(word_at, "channel '" + std::string(w) + "' listed twice");
        seen[static_cast<int>(channel)] = true;
        j.channels.push_back(channel);
      }
      in_.expect_line_end("CHANNELS");
    }
    const int index = skeleton_.size();
    skeleton_.joints.push_back(std::move(j));
    for (;;) {
      in_.skip_space();
      const char* at = in_.position();
      if (in_.at_end()) in_.fail("file ends inside joint '" + skeleton_[index].name + "' (missing '}')");
      std::string_view w = in_.peek_word();
      if (w == "}") {
        in_.word();
        return;
      }
      if (w == "JOINT") {
        if (depth + 1 >= max_depth) in_.fail_at(at, "hierarchy nested deeper than " + std::to_string(max_depth) + " levels");
        in_.word();
        joint(index, depth + 1);
      } else if (w == "End") {
        in_.word();
        std::string_view site = in_.rest_of_line();
        bool brace = !site.empty() && site.back() == '{';
        open_brace(brace);
        Vec3 tip = offset();
        in_.expect_word("}");
        if (skeleton_[index].end_site)
          diagnostics_.warning(in_.location_at(at).to_string() + ": joint '" + skeleton_[index].name +
                               "' has a second End Site; kept the first");
        else
          skeleton_[index].end_site = tip;
      } else if (w == "OFFSET" || w == "CHANNELS") {
        in_.fail_at(at, std::string(w) + " must come right after the joint's '{'");
      } else {
        in_.fail_at(at, "expected JOINT, End Site or '}', found '" + std::string(w) + "'");
      }
    }
  }

  TextScanner& in_;
  Diagnostics& diagnostics_;
  Skeleton skeleton_;
  std::unordered_set<std::string> names_;
};

// Per-channel instruction for turning one motion row into the clip.
struct ChannelSlot {
  int joint;
  int track;  // translation track, or -1 for a rotation channel
  int axis;   // translation axis, or rotation slot within the joint
};

// Parses the motion rows into the clip, in parallel chunks for large files: the rows are
// independent, and turning angles into quaternions costs as much as reading them.
class MotionRows {
 public:
  MotionRows(const InputSource& source, const Skeleton& skeleton, const std::vector<ChannelSlot>& slots,
             const std::vector<int>& rotation_count, Motion& motion, int frames_line)
      : source_(source), skeleton_(skeleton), slots_(slots), rotation_count_(rotation_count), motion_(motion), frames_line_(frames_line) {
    axes_.resize(static_cast<std::size_t>(skeleton.size()));
    for (int j = 0; j < skeleton.size(); ++j) {
      int n = 0;
      for (Channel c : skeleton[j].channels)
        if (is_rotation(c)) axes_[static_cast<std::size_t>(j)][static_cast<std::size_t>(n++)] = channel_axis(c);
    }
  }

  // `in` stands at the first row.
  void parse(TextScanner& in, Diagnostics& diagnostics, int threads) {
    const std::string_view all = source_.bytes();
    const int frames = motion_.frame_count();
    const std::size_t parts = chunk_count(all.size() - in.offset(), threads);
    // A row is any line that is not blank.
    RecordCount split = split_records(all, in.offset(), in.line(), parts, [](std::string_view line) {
      for (char c : line)
        if (!TextScanner::is_blank(c)) return true;
      return false;
    });
    // Rows past the declared count all go to the last chunk that starts within it.
    std::vector<TextChunk> chunks;
    for (const TextChunk& c : split.chunks) {
      if (!chunks.empty() && c.first_record >= frames) {
        chunks.back().end = all.size();
        break;
      }
      chunks.push_back(c);
    }
    run_parts(chunks.size(), [&](std::size_t c) {
      const TextChunk& chunk = chunks[c];
      const bool last = c + 1 == chunks.size();
      const int end_frame = last ? frames : chunks[c + 1].first_record;
      TextScanner part(all.substr(chunk.begin, chunk.end - chunk.begin), source_.name(), chunk.first_line);
      rows(part, chunk.begin, chunk.first_record, end_frame);
      if (last) extra_rows(part, diagnostics);
    });
  }

 private:
  void rows(TextScanner& in, std::size_t base, int first_frame, int end_frame) {
    const std::size_t channel_count = slots_.size();
    const auto& translated = motion_.translated_joints();
    std::vector<double> angles(static_cast<std::size_t>(skeleton_.size()) * 3), sines(angles.size()), cosines(angles.size());
    constexpr std::size_t release_every = std::size_t{4} << 20;
    std::size_t released = 0;
    for (int f = first_frame; f < end_frame; ++f) {
      in.skip_space();  // blank lines between rows are tolerated
      if (in.at_end()) {
        if (end_frame == motion_.frame_count())
          in.fail("file ends after " + std::to_string(f) + " of the " + std::to_string(end_frame) + " frames declared on line " +
                  std::to_string(frames_line_));
        in.fail("motion row of frame " + std::to_string(f) + " is missing");
      }
      // Rest translations first, so position channels on only some axes keep the others.
      for (std::size_t t = 0; t < translated.size(); ++t) motion_.translation(f, static_cast<int>(t)) = skeleton_[translated[t]].offset;
      for (std::size_t c = 0; c < channel_count; ++c) {
        const ChannelSlot& s = slots_[c];
        double v;
        if (!in.next_number_in_row(v, "channel value"))
          in.fail("motion row of frame " + std::to_string(f) + " has " + std::to_string(c) + " values, expected " +
                  std::to_string(channel_count));
        if (s.track >= 0)
          motion_.translation(f, s.track)[s.axis] = v;
        else
          angles[static_cast<std::size_t>(s.joint) * 3 + static_cast<std::size_t>(s.axis)] = degrees_to_radians(v);
      }
      if (!in.at_line_end())
        in.fail("motion row of frame " + std::to_string(f) + " has more than the expected " + std::to_string(channel_count) + " values");
      std::span<Quat> rotations = motion_.frame_rotations(f);
      half_angle_sincos(angles.data(), sines.data(), cosines.data(), angles.size());
      for (std::size_t j = 0; j < rotations.size(); ++j) {
        Quat q = Quat::Identity();
        for (int a = 0; a < rotation_count_[j]; ++a) {
          const std::size_t at = j * 3 + static_cast<std::size_t>(a);
          if (angles[at] != 0.0) multiply_axis_rotation(q, axes_[j][static_cast<std::size_t>(a)], sines[at], cosines[at]);
        }
        rotations[j] = q;
      }
      if (in.offset() >= released + release_every) {
        source_.release(base + released, base + in.offset());
        released = in.offset();
      }
    }
  }

  // Rows past the declared count: read what was declared and say so.
  void extra_rows(TextScanner& in, Diagnostics& diagnostics) {
    int extra = 0;
    const int extra_line = in.line() + 1;
    for (;;) {
      in.next_line();
      in.skip_space();
      if (in.at_end()) break;
      ++extra;
    }
    const int frames = motion_.frame_count();
    if (extra > 0)
      diagnostics.warning(source_.name() + ":" + std::to_string(extra_line) + ": " + std::to_string(extra) + " more motion line" +
                          (extra == 1 ? "" : "s") + " than 'Frames: " + std::to_string(frames) + "' declares; read " +
                          std::to_string(frames) + " frames");
  }

  const InputSource& source_;
  const Skeleton& skeleton_;
  const std::vector<ChannelSlot>& slots_;
  const std::vector<int>& rotation_count_;
  Motion& motion_;
  int frames_line_;
  std::vector<std::array<Axis, 3>> axes_;
};

}  // namespace

Clip read(const InputSource& source, const ReadSettings& settings, Diagnostics& diagnostics) {
  TextScanner in(source.bytes(), source.name());
  in.skip_space();
  if (in.at_end()) in.fail("empty file (expected HIERARCHY)");

  Clip clip;
  clip.skeleton = HierarchyParser(in, diagnostics).parse();
  Skeleton& skeleton = clip.skeleton;

  in.expect_word("MOTION");
  in.expect_line_end("MOTION");
  in.expect_word("Frames:");
  const int frames_line = in.line();
  const char* frames_at = (in.skip_blank(), in.position());
  long long declared = in.integer_in_line("frame count");
  if (declared < 0) in.fail_at(frames_at, "frame count must not be negative, found " + std::to_string(declared));
  in.expect_line_end("the frame count");
  in.expect_word("Frame");
  in.expect_word("Time:");
  const char* time_at = (in.skip_blank(), in.position());
  double frame_time = in.number_in_line("frame time");
  if (!(frame_time > 0)) in.fail_at(time_at, "frame time must be positive, found " + std::to_string(frame_time));
  const auto frame_time_text_size = static_cast<std::size_t>(in.position() - time_at);
  const int frame_time_decimals = decimals_written(std::string_view(time_at, frame_time_text_size));
  in.expect_line_end("the frame time");

  // Which translation tracks and rotation slots the channels feed.
  std::vector<int> translated;
  for (int j = 0; j < skeleton.size(); ++j)
    if (std::any_of(skeleton[j].channels.begin(), skeleton[j].channels.end(), is_translation)) translated.push_back(j);
  std::vector<ChannelSlot> slots;
  std::vector<int> rotation_count(static_cast<std::size_t>(skeleton.size()), 0);
  for (int j = 0, track = 0; j < skeleton.size(); ++j) {
    bool has_track = !translated.empty() && track < static_cast<int>(translated.size()) && translated[static_cast<std::size_t>(track)] == j;
    for (Channel c : skeleton[j].channels) {
      if (is_translation(c))
        slots.push_back({j, track, static_cast<int>(channel_axis(c))});
      else
        slots.push_back({j, -1, rotation_count[static_cast<std::size_t>(j)]++});
    }
    if (has_track) ++track;
  }
  const std::size_t channel_count = slots.size();

  // Every value takes at least two bytes ("0 "); a count the file cannot hold is refused
  // before anything is allocated for it.
  const std::size_t remaining = source.bytes().size() - in.offset();
  const std::size_t per_frame = std::max<std::size_t>(1, 2 * channel_count);
  if (static_cast<unsigned long long>(declared) > remaining / per_frame + 1)
    throw Error(ErrorCode::bad_input,
                "Frames: " + std::to_string(declared) + " cannot fit in the " + std::to_string(remaining) + " bytes left in the file (" +
                    std::to_string(channel_count) + " channels per frame)",
                SourceLocation{source.name(), frames_line, 0});
  // Joints without channels cost memory in every frame and no bytes in the file.
  check_motion_budget(static_cast<double>(declared), skeleton.size(), static_cast<double>(translated.size()),
                      motion_budget_bytes(settings.max_memory_mb, source.bytes().size()), source.name(), "--opt max_memory=MB");
  const int frame_count = static_cast<int>(declared);

  const double stated_rate = frame_rate_from_frame_time(frame_time, frame_time_decimals);
  clip.motion = Motion(frame_count, skeleton.size(), settings.fps > 0 ? settings.fps : stated_rate, translated);
  MotionRows rows{source, skeleton, slots, rotation_count, clip.motion, frames_line};
  rows.parse(in, diagnostics, settings.threads);

  clip.metadata.name = std::filesystem::path(source.name()).stem().string();
  // What the header says, for `mtk info`: a wrong header (CMU's salsa takes say 120 fps,
  // CMU's index 60) is then visible, and --opt fps=N overrides it.
  clip.metadata.properties.emplace_back("frame time", std::string(time_at, frame_time_text_size));
  clip.metadata.up = settings.up == "z" ? UpAxis::z : UpAxis::y;
  if (settings.unit == "auto") {
    LengthUnit unit = guess_length_unit(standing_height(clip));
    clip.metadata.metres_per_unit = unit.metres;
    clip.metadata.unit_name = unit.name;
    clip.metadata.unit_guessed = true;
  } else {
    auto unit = parse_length_unit(settings.unit);
    if (!unit) throw Error(ErrorCode::usage, "unknown length unit '" + settings.unit + "' (m, cm, mm, in, ft, cmu or metres per unit)");
    clip.metadata.metres_per_unit = unit->metres;
    clip.metadata.unit_name = unit->name;
  }
  return clip;
}

}  // namespace mtk::bvh
