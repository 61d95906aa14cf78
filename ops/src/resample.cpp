#include <mtk/ops/resample.hpp>

#include <mtk/error.hpp>
#include <mtk/options.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mtk {

Clip resample(Clip clip, double out_rate, double max_memory_mb, const std::string& budget_hint) {
  if (!(out_rate > 0)) throw Error(ErrorCode::usage, "resample fps must be positive");
  const Motion& in = clip.motion;
  const double in_rate = in.frame_rate;
  if (in.frame_count() == 0 || out_rate == in_rate) {
    clip.motion.frame_rate = out_rate;
    return clip;
  }
  // Output frame k is at time k / out_rate, i.e. input frame position k * in_rate / out_rate.
  const double last = in.frame_count() - 1;
  const double frame_estimate = std::floor(last * out_rate / in_rate + 1e-9) + 1;
  // A marker track costs what a translation track does (a Vec3 per frame).
  const double tracks_and_markers = static_cast<double>(in.translated_joints().size() + clip.markers.count());
  const double in_bytes = motion_bytes(in.frame_count(), in.joint_count(), tracks_and_markers);
  check_motion_budget(frame_estimate, in.joint_count(), tracks_and_markers,
                      motion_budget_bytes(max_memory_mb, static_cast<std::size_t>(in_bytes)),
                      "resample to " + number_text(out_rate) + " fps", budget_hint);
  if (frame_estimate > std::numeric_limits<int>::max())
    throw Error(ErrorCode::usage, "resampling to " + number_text(out_rate) + " fps would make " + number_text(frame_estimate) + " frames");
  const int frames = static_cast<int>(frame_estimate);
  Motion out(static_cast<int>(frames), in.joint_count(), out_rate, in.translated_joints());
  const int tracks = static_cast<int>(in.translated_joints().size());
  // Markers are interpolated linearly, in the same pass; a frame next to a gap is a gap,
  // unless it falls on a seen input frame.
  const std::size_t markers = clip.markers.count();
  std::vector<Vec3> marker_positions(static_cast<std::size_t>(frames) * markers);
  for (int k = 0; k < out.frame_count(); ++k) {
    const double u = k * in_rate / out_rate;
    int i = static_cast<int>(std::floor(u));
    double a = u - i;
    if (i >= in.frame_count() - 1) {
      i = in.frame_count() - 1;
      a = 0;
    }
    for (int j = 0; j < in.joint_count(); ++j)
      out.rotation(k, j) = a == 0 ? in.rotation(i, j) : in.rotation(i, j).slerp(a, in.rotation(i + 1, j)).normalized();
    for (int t = 0; t < tracks; ++t)
      out.translation(k, t) = a == 0 ? in.translation(i, t) : Vec3((1 - a) * in.translation(i, t) + a * in.translation(i + 1, t));
    for (std::size_t m = 0; m < markers; ++m)
      marker_positions[static_cast<std::size_t>(k) * markers + m] =
          a == 0 ? clip.markers.at(i, m) : Vec3((1 - a) * clip.markers.at(i, m) + a * clip.markers.at(i + 1, m));
  }
  // Contacts are flags: each output frame takes the nearest input frame's.
  if (!clip.contacts.empty()) {
    const std::size_t n = clip.contacts.joints.size();
    std::vector<unsigned char> flags(static_cast<std::size_t>(frames) * n);
    for (int k = 0; k < frames; ++k) {
      const auto i = static_cast<std::size_t>(std::min<double>(std::round(k * in_rate / out_rate), last));
      std::copy_n(clip.contacts.flags.begin() + static_cast<std::ptrdiff_t>(i * n), n, flags.begin() + static_cast<std::ptrdiff_t>(k * n));
    }
    clip.contacts.flags = std::move(flags);
  }
  if (markers > 0) clip.markers.positions = std::move(marker_positions);
  clip.motion = std::move(out);
  return clip;
}

}  // namespace mtk
