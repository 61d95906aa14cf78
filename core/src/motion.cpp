#include <mtk/motion.hpp>

#include <algorithm>
#include <cassert>

namespace mtk {

Motion::Motion(int frame_count, int joint_count, double rate, std::vector<int> translated_joints)
    : frame_rate(rate), frames_(frame_count), joints_(joint_count), translated_(std::move(translated_joints)) {
  assert(std::is_sorted(translated_.begin(), translated_.end()));
  rotations_.assign(static_cast<std::size_t>(frames_) * static_cast<std::size_t>(joints_), Quat::Identity());
  translations_.assign(static_cast<std::size_t>(frames_) * translated_.size(), Vec3::Zero());
}

double Motion::duration() const {
  if (frames_ < 2 || frame_rate <= 0) return 0.0;
  return (frames_ - 1) / frame_rate;
}

std::span<Quat> Motion::frame_rotations(int frame) {
  return {rotations_.data() + index(frame, 0), static_cast<std::size_t>(joints_)};
}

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

void Motion::resize_frames(int frame_count) {
  frames_ = frame_count;
  rotations_.resize(static_cast<std::size_t>(frames_) * static_cast<std::size_t>(joints_), Quat::Identity());
  translations_.resize(static_cast<std::size_t>(frames_) * translated_.size(), Vec3::Zero());
}

}  // namespace mtk
