#include "asf_amc.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/detail/text_chunks.hpp>
#include <mtk/detail/text_scanner.hpp>
#include <mtk/threads.hpp>

#include <algorithm>
#include <filesystem>
#include <thread>
#include <unordered_map>

namespace mtk::asf_amc {

namespace {

// A frame starts on a line holding only an integer.
bool is_frame_number_line(std::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && TextScanner::is_blank(line[i])) ++i;
  std::size_t digits = i;
  while (i < line.size() && line[i] >= '0' && line[i] <= '9') ++i;
  if (i == digits) return false;
  while (i < line.size() && TextScanner::is_blank(line[i])) ++i;
  return i == line.size();
}

std::string dof_list(const Joint& joint) {
  std::string out;
  for (Channel c : joint.channels) out += (out.empty() ? "" : " ") + std::string(to_string(c));
  return out.empty() ? "none" : out;
}

// Frame numbers beyond this are hostile; the bound keeps "number + 1" from overflowing.
constexpr long long max_frame_number = 1LL << 53;

class AmcParser {
 public:
  AmcParser(const InputSource& source, const Skeleton& asf, double frame_rate, double max_memory_mb, Diagnostics& diagnostics)
      : source_(source), asf_(asf), joints_(asf.joints), frame_rate_(frame_rate), max_memory_mb_(max_memory_mb), diagnostics_(diagnostics) {
    for (int j = 0; j < joints_.size(); ++j) {
      index_.emplace(joints_[j].name, j);
      // What store() would otherwise work out from the joint's channels in every frame.
      rotation_plans_.push_back(channel_rotation_plan(joints_[j]));
      ChannelMap map;
      const std::vector<Channel>& channels = joints_[j].channels;
      for (std::size_t c = 0; c < channels.size(); ++c) {
        const auto at = static_cast<std::uint8_t>(c);
        if (is_rotation(channels[c])) {
          if (map.rotations < 3) map.rotation[map.rotations++] = at;
        } else if (is_translation(channels[c])) {
          if (map.translations == 3) continue;  // a channel listed twice: the skeleton's checks refuse it
          map.translation_axis[map.translations] = static_cast<std::uint8_t>(channel_axis(channels[c]));
          map.translation[map.translations++] = at;
        } else {
          map.length = static_cast<int>(c);
        }
      }
      channel_maps_.push_back(map);
    }
  }

  Clip parse(int threads) {
    TextScanner in(source_.bytes(), source_.name());
    header(in);
    const std::string_view all = source_.bytes();
    const std::size_t parts = chunk_count(all.size() - in.offset(), threads);
    // Counting frames first sizes the motion exactly: no growth, no over-allocation.
    RecordCount split = split_records(all, in.offset(), in.line(), parts, is_frame_number_line);
    if (split.records == 0) {
      in.skip_space();
      if (in.at_end()) in.fail("no frames (expected a frame number)");
      in.fail("expected a frame number, found '" + std::string(in.peek_word()) + "'");
    }

    plan_translations();
    // A frame number alone on a line is a few bytes, a frame of every joint is not.
    check_motion_budget(split.records, joints_.size(), static_cast<double>(translated_.size()),
                        motion_budget_bytes(max_memory_mb_, all.size()), source_.name(), "--opt max_memory=MB");
    Clip clip;
    clip.skeleton = joints_;
    clip.motion = Motion(split.records, joints_.size(), frame_rate_, translated_);
    std::vector<long long> first_numbers(split.chunks.size());
    run_parts(split.chunks.size(), [&](std::size_t c) {
      const TextChunk& chunk = split.chunks[c];
      TextScanner part(all.substr(chunk.begin, chunk.end - chunk.begin), source_.name(), chunk.first_line);
      int end_frame = c + 1 < split.chunks.size() ? split.chunks[c + 1].first_record : split.records;
      first_numbers[c] = frames(part, clip.motion, chunk.begin, chunk.first_record, end_frame);
    });
    for (std::size_t c = 1; c < split.chunks.size(); ++c) {
      long long expected = first_numbers[c - 1] + (split.chunks[c].first_record - split.chunks[c - 1].first_record);
      if (first_numbers[c] != expected)
        throw Error(ErrorCode::bad_input,
                    "frame number " + std::to_string(first_numbers[c]) + " where " + std::to_string(expected) + " was expected",
                    SourceLocation{source_.name(), split.chunks[c].first_line, 0});
    }

    clip.metadata.name = std::filesystem::path(source_.name()).stem().string();
    clip.metadata.metres_per_unit = metres_per_unit(asf_);
    clip.metadata.unit_name = unit_name(asf_);
    clip.metadata.up = UpAxis::y;
    clip.metadata.properties.push_back({"skeleton", asf_.file});
    return clip;
  }

 private:
  void header(TextScanner& in) {
    degrees_ = asf_.degrees;
    for (;;) {
      in.skip_space();
      if (in.at_end()) in.fail(source_.bytes().empty() ? "empty file (expected AMC motion)" : "no frames (expected a frame number)");
      const char c = in.peek();
      if (c == '#') {
        in.next_line();
      } else if (c == ':') {
        const char* at = in.position();
        std::string_view keyword = in.word_in_line();
        if (keyword == ":DEGREES")
          degrees_ = true;
        else if (keyword == ":RADIANS")
          degrees_ = false;
        else if (keyword != ":FULLY-SPECIFIED")
          diagnostics_.warning(in.location_at(at).to_string() + ": unknown keyword " + std::string(keyword) + " ignored");
        in.next_line();
      } else {
        return;
      }
    }
  }

  // Which joints get a translation track: the root for its T channels, a bone for its
  // tx/ty/tz dofs, and the children of a bone with an `l` dof (the bone's end moves).
  void plan_translations() {
    std::vector<bool> moves(static_cast<std::size_t>(joints_.size()), false);
    for (int j = 0; j < joints_.size(); ++j) {
      for (Channel c : joints_[j].channels) {
        if (is_translation(c)) moves[static_cast<std::size_t>(j)] = true;
        if (c == Channel::length)
          for (int k : joints_.children(j)) moves[static_cast<std::size_t>(k)] = true;
      }
    }
    for (int j = 0; j < joints_.size(); ++j)
      if (moves[static_cast<std::size_t>(j)]) translated_.push_back(j);
  }

  // Parses frames [first_frame, end_frame) of one chunk; returns the first frame's number.
  long long frames(TextScanner& in, Motion& motion, std::size_t base, int first_frame, int end_frame) {
    const auto joint_count = static_cast<std::size_t>(joints_.size());
    std::vector<double> values(joint_count * 7, 0.0);
    std::vector<int> seen(joint_count, -1);  // frame in which each joint was last given
    std::vector<int> order;                  // bone order of the previous frame, to guess the next name
    order.reserve(joint_count);
    AngleScratch scratch;
    long long first_number = 0, previous_number = 0;
    constexpr std::size_t release_every = std::size_t{4} << 20;
    std::size_t released = 0;
    for (int f = first_frame; f < end_frame; ++f) {
      in.skip_space();
      const char* at = in.position();
      long long number = in.integer_in_line("frame number");
      if (number < -max_frame_number || number > max_frame_number)
        in.fail_at(at, "frame number " + std::to_string(number) + " is out of range (at most " + std::to_string(max_frame_number) + ")");
      if (f == first_frame)
        first_number = number;
      else if (number != previous_number + 1)
        in.fail_at(at, "frame number " + std::to_string(number) + " follows " + std::to_string(previous_number));
      previous_number = number;
      in.expect_line_end("the frame number");
      std::fill(values.begin(), values.end(), 0.0);
      std::size_t guess = 0;
      std::vector<int> this_order;
      this_order.reserve(order.size());
      for (;;) {
        in.skip_space();
        if (in.at_end()) break;
        // Only a line holding nothing but an integer starts the next frame.
        if (std::isdigit(static_cast<unsigned char>(in.peek())) && is_frame_number_line(in.line_ahead())) break;
        const char* name_at = in.position();
        std::string_view name = in.word_in_line();
        int j = -1;
        if (guess < order.size() && joints_[order[guess]].name == name)
          j = order[guess];
        else {
          auto it = index_.find(name);
          if (it == index_.end()) in.fail_at(name_at, "unknown bone '" + std::string(name) + "' (not in " + asf_.file + ")");
          j = it->second;
        }
        ++guess;
        const auto u = static_cast<std::size_t>(j);
        if (seen[u] == f) in.fail_at(name_at, "bone '" + std::string(name) + "' given twice in frame " + std::to_string(number));
        seen[u] = f;
        this_order.push_back(j);
        const Joint& joint = joints_[j];
        const std::size_t n = joint.channels.size();
        for (std::size_t c = 0; c < n; ++c) {
          if (!in.next_number_in_row(values[u * 7 + c], "dof value"))
            in.fail("bone '" + joint.name + "' has " + std::to_string(c) + " value" + (c == 1 ? "" : "s") + ", its dof list (" +
                    dof_list(joint) + ") needs " + std::to_string(n));
        }
        if (!in.at_line_end())
          in.fail("bone '" + joint.name + "' has more than the " + std::to_string(n) + " values of its dof list (" + dof_list(joint) + ")");
        in.next_line();
      }
      order.swap(this_order);
      store(motion, f, values, scratch);
      if (in.offset() >= released + release_every) {
        source_.release(base + released, base + in.offset());
        released = in.offset();
      }
    }
    return first_number;
  }

  // A chunk's room for one frame's angles and their half-angle sines and cosines.
  struct AngleScratch {
    std::vector<double> angles, sines, cosines;
  };

  // Turns one frame's dof values into rotations and translations.
  void store(Motion& motion, int f, const std::vector<double>& values, AngleScratch& scratch) {
    std::span<Quat> rotations = motion.frame_rotations(f);
    for (std::size_t t = 0; t < translated_.size(); ++t) motion.translation(f, static_cast<int>(t)) = joints_[translated_[t]].offset;
    // The frame's rotation angles first, then their sines all at once (vector math).
    const auto joint_count = static_cast<std::size_t>(joints_.size());
    std::vector<double>& angles = scratch.angles;
    angles.assign(3 * joint_count, 0.0);
    scratch.sines.resize(3 * joint_count);
    scratch.cosines.resize(3 * joint_count);
    for (std::size_t u = 0; u < joint_count; ++u) {
      const ChannelMap& map = channel_maps_[u];
      for (std::size_t k = 0; k < map.rotations; ++k) {
        const double v = values[u * 7 + map.rotation[k]];
        angles[3 * u + k] = degrees_ ? degrees_to_radians(v) : v;
      }
    }
    half_angle_sincos(angles.data(), scratch.sines.data(), scratch.cosines.data(), angles.size());
    for (int j = 0; j < joints_.size(); ++j) {
      const Joint& joint = joints_[j];
      const auto u = static_cast<std::size_t>(j);
      const ChannelMap& map = channel_maps_[u];
      // The joint's three slots: channel_rotation takes as many as the joint has rotation channels.
      rotations[u] = channel_rotation(rotation_plans_[u], scratch.sines.data() + 3 * u, scratch.cosines.data() + 3 * u);
      if (map.translations > 0) {
        Vec3& t = motion.translation(f, motion.track_of(j));
        if (joint.parent < 0) {
          // Root translation is absolute, in the world frame.
          for (std::size_t k = 0; k < map.translations; ++k) t[map.translation_axis[k]] = values[u * 7 + map.translation[k]];
        } else {
          Vec3 shift = Vec3::Zero();
          for (std::size_t k = 0; k < map.translations; ++k) shift[map.translation_axis[k]] = values[u * 7 + map.translation[k]];
          t += joint.channel_frame * shift;  // a bone moves along its own axes
        }
      }
      const double length_change = map.length >= 0 ? values[u * 7 + static_cast<std::size_t>(map.length)] : 0.0;
      if (length_change != 0) {
        const Vec3& bone = asf_.bone_vector[u];
        const double len = bone.norm();
        if (len > 0)
          for (int k : joints_.children(j)) motion.translation(f, motion.track_of(k)) += bone / len * length_change;
      }
    }
  }

  const InputSource& source_;
  const Skeleton& asf_;
  const mtk::Skeleton& joints_;
  std::vector<ChannelRotationPlan> rotation_plans_;  // one per joint
  // Where a joint's values sit in its row of 7: rotations (the first three, in channel
  // order), translations with their axes, and the length channel (-1: none).
  struct ChannelMap {
    std::uint8_t rotation[3] = {0, 0, 0}, rotations = 0;
    std::uint8_t translation[3] = {0, 0, 0}, translation_axis[3] = {0, 0, 0}, translations = 0;
    int length = -1;
  };
  std::vector<ChannelMap> channel_maps_;
  double frame_rate_;
  double max_memory_mb_;
  Diagnostics& diagnostics_;
  bool degrees_ = true;
  std::unordered_map<std::string_view, int> index_;
  std::vector<int> translated_;
};

}  // namespace

Clip read_amc(const InputSource& source, const Skeleton& skeleton, double frame_rate, double max_memory_mb, Diagnostics& diagnostics) {
  return AmcParser(source, skeleton, frame_rate, max_memory_mb, diagnostics).parse(static_cast<int>(std::min(thread_budget(), 64u)));
}

}  // namespace mtk::asf_amc
