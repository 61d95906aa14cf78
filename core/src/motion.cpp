#include <mtk/detail/huge_pages.hpp>
#include <mtk/error.hpp>
#include <mtk/motion.hpp>

#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace mtk {

namespace {

// Before the first touch (see huge_pages.hpp).
template <class T>
void reserve_in_huge_pages(std::vector<T>& array, std::size_t count) {
  array.reserve(count);
  detail::advise_huge_pages(array.data(), count * sizeof(T));
}

}  // namespace

Motion::Motion(int frame_count, int joint_count, double rate, std::vector<int> translated_joints)
    : frame_rate(rate), frames_(frame_count), joints_(joint_count), translated_(std::move(translated_joints)) {
  assert(std::is_sorted(translated_.begin(), translated_.end()));
  const std::size_t rotation_count = static_cast<std::size_t>(frames_) * static_cast<std::size_t>(joints_);
  const std::size_t translation_count = static_cast<std::size_t>(frames_) * translated_.size();
  reserve_in_huge_pages(rotations_, rotation_count);
  reserve_in_huge_pages(translations_, translation_count);
  rotations_.assign(rotation_count, Quat::Identity());
  translations_.assign(translation_count, Vec3::Zero());
}

double Motion::duration() const {
  if (frames_ < 2 || frame_rate <= 0) return 0.0;
  return (frames_ - 1) / frame_rate;
}

std::span<Quat> Motion::frame_rotations(int frame) { return {rotations_.data() + index(frame, 0), static_cast<std::size_t>(joints_)}; }

std::span<const Quat> Motion::frame_rotations(int frame) const {
  return {rotations_.data() + index(frame, 0), static_cast<std::size_t>(joints_)};
}

int Motion::track_of(int joint) const {
  auto it = std::lower_bound(translated_.begin(), translated_.end(), joint);
  if (it == translated_.end() || *it != joint) return -1;
  return static_cast<int>(it - translated_.begin());
}

Motion Motion::slice(int begin, int end) const {
  assert(0 <= begin && begin <= end && end <= frames_);
  Motion out;
  out.frame_rate = frame_rate;
  out.frames_ = end - begin;
  out.joints_ = joints_;
  out.translated_ = translated_;
  out.rotations_.assign(rotations_.begin() + static_cast<std::ptrdiff_t>(index(begin, 0)),
                        rotations_.begin() + static_cast<std::ptrdiff_t>(index(end, 0)));
  const std::size_t t = translated_.size();
  out.translations_.assign(translations_.begin() + static_cast<std::ptrdiff_t>(begin * t),
                           translations_.begin() + static_cast<std::ptrdiff_t>(end * t));
  return out;
}

double frame_rate_from_frame_time(double frame_time, int decimals) {
  if (!(frame_time > 0)) return 0.0;
  const double rate = 1.0 / frame_time;
  // Half a unit of the last written digit, plus a hair for the decimal-to-binary step.
  const double half_digit = 0.5 * std::pow(10.0, -std::clamp(decimals, 0, 17)) * (1 + 1e-9);
  const double candidates[] = {std::round(rate), 24000.0 / 1001, 30000.0 / 1001, 60000.0 / 1001};
  for (double candidate : candidates)
    if (candidate > 0 && std::abs(1.0 / candidate - frame_time) <= half_digit && std::abs(candidate - rate) <= 1e-3 * rate)
      return candidate;
  return rate;
}

int decimals_written(std::string_view text) {
  const std::size_t point = text.find('.');
  const std::size_t exponent = text.find_first_of("eE");
  int decimals = 0;
  if (point != std::string_view::npos) decimals = static_cast<int>(std::min(exponent, text.size()) - point - 1);
  if (exponent != std::string_view::npos) {
    std::size_t digits = exponent + 1;
    if (digits < text.size() && text[digits] == '+') ++digits;
    int e = 0;
    std::from_chars(text.data() + digits, text.data() + text.size(), e);
    decimals -= std::clamp(e, -400, 400);
  }
  return std::max(0, decimals);
}

std::string shortest_float_text(float value) {
  char text[32];
  auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  return ec == std::errc() ? std::string(text, end) : std::string();
}

double motion_bytes(double frames, double joints, double translated_joints) {
  return frames * (joints * static_cast<double>(sizeof(Quat)) + translated_joints * static_cast<double>(sizeof(Vec3)));
}

double motion_budget_bytes(double max_megabytes, std::size_t input_bytes) {
  if (max_megabytes > 0) return max_megabytes * 1e6;
  return 32e6 + 16.0 * static_cast<double>(input_bytes);
}

void check_motion_budget(double frames, double joints, double translated_joints, double budget_bytes, const std::string& file,
                         const std::string& how_to_raise) {
  const double bytes = motion_bytes(frames, joints, translated_joints);
  if (bytes <= budget_bytes) return;
  char text[256];
  std::snprintf(text, sizeof text, "needs %.0f frames x %.0f joints (%.0f MB), over the memory budget of %.0f MB", frames, joints,
                std::ceil(bytes / 1e6), budget_bytes / 1e6);
  throw Error(ErrorCode::bad_input, std::string(text) + "; raise it with " + how_to_raise, SourceLocation{file});
}

}  // namespace mtk
