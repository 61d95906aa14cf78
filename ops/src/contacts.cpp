#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/contacts.hpp>
#include <mtk/ops/retarget.hpp>

#include <algorithm>
#include <cmath>
#include <deque>

namespace mtk {

namespace {

// Frame-major world positions (metres) of the named joints and End Sites.
std::vector<Vec3> tested_positions(const Clip& clip, const std::vector<JointSource>& sources) {
  const Skeleton& skeleton = clip.skeleton;
  const int frames = clip.motion.frame_count();
  const std::vector<Vec3> joints = world_positions(clip);
  const std::vector<Vec3> ends = world_end_sites(skeleton, clip.motion, 0, frames);
  std::vector<int> end_index(static_cast<std::size_t>(skeleton.size()), -1);
  int ends_per_frame = 0;
  for (int j = 0; j < skeleton.size(); ++j)
    if (skeleton[j].end_site) end_index[static_cast<std::size_t>(j)] = ends_per_frame++;
  const std::size_t n = sources.size(), per_frame = static_cast<std::size_t>(skeleton.size());
  std::vector<Vec3> out(static_cast<std::size_t>(frames) * n);
  for (std::size_t f = 0; f < static_cast<std::size_t>(frames); ++f)
    for (std::size_t k = 0; k < n; ++k) {
      const auto j = static_cast<std::size_t>(sources[k].joint);
      out[f * n + k] = (sources[k].end_site ? ends[f * static_cast<std::size_t>(ends_per_frame) + static_cast<std::size_t>(end_index[j])]
                                            : joints[f * per_frame + j]) *
                       clip.metadata.metres_per_unit;
    }
  return out;
}

// The minimum of values[f - radius, f + radius] for every f (a monotonic queue: linear time).
std::vector<double> window_minimum(const std::vector<double>& values, int radius) {
  const int n = static_cast<int>(values.size());
  std::vector<double> out(values.size());
  std::deque<int> candidates;  // indices, values increasing
  int next = 0;
  for (int f = 0; f < n; ++f) {
    for (; next < n && next <= f + radius; ++next) {
      while (!candidates.empty() && values[static_cast<std::size_t>(candidates.back())] >= values[static_cast<std::size_t>(next)])
        candidates.pop_back();
      candidates.push_back(next);
    }
    while (candidates.front() < f - radius) candidates.pop_front();
    out[static_cast<std::size_t>(f)] = values[static_cast<std::size_t>(candidates.front())];
  }
  return out;
}

void check(const ContactSettings& settings) {
  if (!(settings.height > 0) || !(settings.speed > 0) || !(settings.hysteresis >= 1) || !(settings.min_duration >= 0))
    throw Error(ErrorCode::usage, "contacts: height and speed must be positive, hysteresis at least 1, min_duration not negative");
}

}  // namespace

void remove_short_runs(std::vector<unsigned char>& flags, unsigned char value, int frames) {
  const int n = static_cast<int>(flags.size());
  for (int begin = 0; begin < n;) {
    int end = begin;
    while (end < n && flags[static_cast<std::size_t>(end)] == flags[static_cast<std::size_t>(begin)]) ++end;
    // A gap is only filled between two contacts, not at the clip's ends.
    const bool inner = value == 1 || (begin > 0 && end < n);
    if (flags[static_cast<std::size_t>(begin)] == value && end - begin < frames && inner)
      std::fill(flags.begin() + begin, flags.begin() + end, static_cast<unsigned char>(1 - value));
    begin = end;
  }
}

Contacts detect_contacts(const Clip& clip, const ContactSettings& settings) {
  const Skeleton& skeleton = clip.skeleton;
  check(settings);
  Contacts contacts;
  std::vector<JointSource> sources;
  if (settings.joints.empty()) {
    const JointMap map = joint_map(clip, settings.map);
    for (const char* foot : {"LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase"})
      for (const auto& [target, source] : map)
        if (target == foot) sources.push_back(find_joint_source(skeleton, source));
    if (sources.empty()) throw Error(ErrorCode::bad_input, "contacts: the map '" + settings.map + "' names no feet; give joints=...");
  } else {
    for (const std::string& name : settings.joints) {
      sources.push_back(find_joint_source(skeleton, name));
      if (sources.back().joint < 0) throw Error(ErrorCode::usage, "contacts: the clip has no joint '" + name + "'");
    }
  }
  for (const JointSource& s : sources) contacts.joints.push_back(skeleton[s.joint].name + (s.end_site ? "@end" : ""));

  const int frames = clip.motion.frame_count();
  if (frames == 0) {
    contacts.flags.clear();
    return contacts;
  }
  contacts.flags = contact_flags(tested_positions(clip, sources), sources.size(), clip.metadata.up, clip.motion.frame_rate, settings);
  return contacts;
}

std::vector<unsigned char> contact_flags(const std::vector<Vec3>& p, std::size_t n, UpAxis up_axis, double rate,
                                         const ContactSettings& settings) {
  check(settings);
  const int frames = n ? static_cast<int>(p.size() / n) : 0;
  std::vector<unsigned char> out(static_cast<std::size_t>(frames) * n, 0);
  const Vec3 up = up_axis == UpAxis::y ? Vec3::UnitY() : Vec3::UnitZ();
  const int min_frames = static_cast<int>(std::lround(settings.min_duration * rate));
  auto at = [&](int f, std::size_t k) -> const Vec3& { return p[static_cast<std::size_t>(f) * n + k]; };
  for (std::size_t k = 0; k < n; ++k) {
    // The joint's ground level: the lowest it gets within half a second either side. Local,
    // because real floors are not level over a capture volume (07_01's differs by 5 cm along
    // the walk); half a second holds a stance of each foot in a walk or a run, and takes
    // the apex of a jump off the ground.
    std::vector<double> heights(static_cast<std::size_t>(frames));
    for (int f = 0; f < frames; ++f) heights[static_cast<std::size_t>(f)] = at(f, k).dot(up);
    const std::vector<double> ground = window_minimum(heights, static_cast<int>(std::lround(0.5 * rate)));
    std::vector<unsigned char> flags(static_cast<std::size_t>(frames), 0);
    bool in_contact = false;
    for (int f = 0; f < frames; ++f) {
      // Central difference (one-sided at the ends), in metres per second.
      const int a = std::max(f - 1, 0), b = std::min(f + 1, frames - 1);
      const double speed = b > a ? (at(b, k) - at(a, k)).norm() * rate / (b - a) : 0.0;
      const double height = heights[static_cast<std::size_t>(f)] - ground[static_cast<std::size_t>(f)];
      const double slack = in_contact ? settings.hysteresis : 1.0;
      in_contact = height < settings.height * slack && speed < settings.speed * slack;
      flags[static_cast<std::size_t>(f)] = in_contact ? 1 : 0;
    }
    remove_short_runs(flags, 0, min_frames);
    remove_short_runs(flags, 1, min_frames);
    for (int f = 0; f < frames; ++f) out[static_cast<std::size_t>(f) * n + k] = flags[static_cast<std::size_t>(f)];
  }
  return out;
}

}  // namespace mtk
