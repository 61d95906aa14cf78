#pragma once
// Animated values of a clip: a local rotation per joint per frame, and a local translation
// for the joints whose translation is animated (the root, usually; every joint in some
// BVH exports).

#include <mtk/math.hpp>

#include <span>
#include <vector>

namespace mtk {

class Motion {
 public:
  Motion() = default;
  // All rotations identity; translation tracks for `translated_joints` (ascending) zero.
  Motion(int frame_count, int joint_count, double frame_rate, std::vector<int> translated_joints);

  double frame_rate = 0.0;  // frames per second

  int frame_count() const { return frames_; }
  int joint_count() const { return joints_; }
  double duration() const;  // seconds from first to last frame

  Quat& rotation(int frame, int joint) { return rotations_[index(frame, joint)]; }
  const Quat& rotation(int frame, int joint) const { return rotations_[index(frame, joint)]; }
  std::span<Quat> frame_rotations(int frame);
  std::span<const Quat> frame_rotations(int frame) const;

  // Joints with animated translation, ascending; track t belongs to translated_joints()[t].
  const std::vector<int>& translated_joints() const { return translated_; }
  int track_of(int joint) const;  // -1 when the joint's translation is the rest offset
  Vec3& translation(int frame, int track) { return translations_[static_cast<std::size_t>(frame) * translated_.size() + static_cast<std::size_t>(track)]; }
  const Vec3& translation(int frame, int track) const { return translations_[static_cast<std::size_t>(frame) * translated_.size() + static_cast<std::size_t>(track)]; }

  // Frames [begin, end) as a new motion.
  Motion slice(int begin, int end) const;
  // Changes the number of frames; new frames are identity rotations and zero translations.
  void resize_frames(int frame_count);

  // Raw storage, for bulk algorithms.
  std::vector<Quat>& rotations() { return rotations_; }
  const std::vector<Quat>& rotations() const { return rotations_; }
  std::vector<Vec3>& translations() { return translations_; }
  const std::vector<Vec3>& translations() const { return translations_; }

 private:
  std::size_t index(int frame, int joint) const {
    return static_cast<std::size_t>(frame) * static_cast<std::size_t>(joints_) + static_cast<std::size_t>(joint);
  }
  int frames_ = 0;
  int joints_ = 0;
  std::vector<int> translated_;
  std::vector<Quat> rotations_;
  std::vector<Vec3> translations_;
};

}  // namespace mtk
