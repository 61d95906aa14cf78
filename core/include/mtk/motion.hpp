#pragma once
// Animated values of a clip: a local rotation per joint per frame, and a local translation
// for the joints whose translation is animated (the root, usually; every joint in some
// BVH exports).

#include <mtk/math.hpp>

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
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
  Vec3& translation(int frame, int track) {
    return translations_[static_cast<std::size_t>(frame) * translated_.size() + static_cast<std::size_t>(track)];
  }
  const Vec3& translation(int frame, int track) const {
    return translations_[static_cast<std::size_t>(frame) * translated_.size() + static_cast<std::size_t>(track)];
  }

  // Frames [begin, end) as a new motion.
  Motion slice(int begin, int end) const;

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

// The frame rate stated by a frame time written with `decimals` digits after the point: a
// whole-number rate (or NTSC's 24000/1001, 30000/1001, 60000/1001) whose frame time rounds
// to the written value ("Frame Time: .03333" is 30 fps), else the exact reciprocal
// ("0.008342" is 119.875... fps).
double frame_rate_from_frame_time(double frame_time, int decimals);

// Digits after the decimal point of a number as written ("0.03333" -> 5, "8.3e-3" -> 4).
int decimals_written(std::string_view number);

// The shortest decimal that reads back as the float `value`, as text: what a file said
// before a reader stored it as a float (0.008342f -> "0.008342").
std::string shortest_float_text(float value);

// Bytes a Motion of this shape holds.
double motion_bytes(double frames, double joints, double translated_joints);

// What importers and filters may allocate for one motion: `max_megabytes` when it is
// positive, else 32 MB plus 16 times the input's size (a real file's rows cost about as
// much as the frames they become; a hostile one asks for far more than it holds).
double motion_budget_bytes(double max_megabytes, std::size_t input_bytes);

// Throws Error(bad_input) naming `file` when a motion of this shape would exceed
// `budget_bytes`: "needs N frames x J joints (X MB), over the budget of Y MB; raise it
// with <how_to_raise>".
void check_motion_budget(double frames, double joints, double translated_joints, double budget_bytes, const std::string& file,
                         const std::string& how_to_raise);

}  // namespace mtk
