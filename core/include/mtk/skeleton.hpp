#pragma once
// The joint hierarchy of a clip, with enough of each joint's channel layout to write the
// source file back channel for channel.

#include <mtk/diagnostics.hpp>
#include <mtk/math.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mtk {

// No offset or translation of a real clip comes near this (in any unit): beyond it, world
// positions summed over a chain could overflow, and float formats (glTF, EXR) cannot hold
// the value. Clips are refused on import and before every export.
inline constexpr double max_length_value = 1e30;
inline std::string max_length_text() { return "1e30 units (no real motion is that large)"; }

// Deeper than this no real skeleton nests (a few dozen levels), and the formats' readers
// and writers recurse or bound their nesting near it: clips are refused beyond it, so
// every file mtk writes reads back.
inline constexpr int max_skeleton_depth = 256;

// The longest joint name the text readers take (BVH, ASF); writers cut longer ones.
inline constexpr std::size_t max_joint_name_bytes = 1024;

// One animated value of a joint, as a file lists it.
enum class Channel : unsigned char {
  tx,
  ty,
  tz,  // translation along the parent's axes (replaces that offset component)
  rx,
  ry,
  rz,      // rotation about an axis of the joint's channel frame
  length,  // Acclaim "l": change of bone length (kept for the layout; see formats/asf_amc)
};

const char* to_string(Channel channel);  // "tx", "ry", ...
bool is_rotation(Channel channel);
bool is_translation(Channel channel);
Axis channel_axis(Channel channel);  // tx/rx -> x, ...; not for `length`

// How a list of rotation channels composes into one rotation.
enum class RotationComposition : unsigned char {
  first_outermost,  // BVH: "Zrotation Xrotation Yrotation" is Rz * Rx * Ry
  first_innermost,  // Acclaim: "dof rx ry rz" is Rz * Ry * Rx (first listed applied first)
};

struct Joint {
  std::string name;
  int parent = -1;                // index of the parent joint, -1 for a root; always < own index
  Vec3 offset = Vec3::Zero();     // rest translation from the parent joint, in the parent's frame
  std::vector<Channel> channels;  // in file order
  RotationComposition composition = RotationComposition::first_outermost;
  // Rotation channels act about the axes of this frame: local = C * M * C^-1 (Acclaim
  // `axis`); identity for BVH.
  Quat channel_frame = Quat::Identity();
  std::optional<Vec3> end_site;  // tip of a leaf, in this joint's frame
};

class Skeleton {
 public:
  std::vector<Joint> joints;

  int size() const { return static_cast<int>(joints.size()); }
  const Joint& operator[](int j) const { return joints[static_cast<std::size_t>(j)]; }
  Joint& operator[](int j) { return joints[static_cast<std::size_t>(j)]; }

  // Index of the joint with this name, -1 if none.
  int find(std::string_view name) const;
  std::vector<int> children(int joint) const;
  int depth(int joint) const;  // 0 for a root

  // Rotation axes of a joint, outermost first (composition already applied).
  std::vector<Axis> rotation_axes(int joint) const;
  int channel_count() const;  // over all joints

  // Problems with the hierarchy itself (parent order, names, depth, finite offsets); empty if none.
  std::vector<std::string> problems() const;
};

// Joint names as a format can write them. `clean` rewrites one name for the format (a
// control character that would end a BVH line, a quote in FBX text); then an empty name
// becomes "joint<N>" and one equal to an earlier name gets "_2", "_3"..., so names stay
// unique. When `changed` is given, "'old' as 'new'" (printable) is added for each name
// that changed.
std::vector<std::string> writable_names(const Skeleton& skeleton, const std::function<std::string(const std::string&)>& clean,
                                        std::vector<std::string>* changed = nullptr);
// Warns, through `diagnostics`, that `format` could not hold these names as they were
// (what writable_names listed), the first few by name; nothing when none changed.
void warn_renamed(const std::vector<std::string>& changed, const std::string& format, Diagnostics& diagnostics);
// A copy of `skeleton` with writable_names(skeleton, clean) as its names, warning as
// warn_renamed does; and a unique name for a joint's tip ("<name>_end"), given the names
// taken so far (which it joins).
Skeleton with_writable_names(const Skeleton& skeleton, const std::function<std::string(const std::string&)>& clean,
                             const std::string& format, Diagnostics& diagnostics);
std::string unique_tip_name(const std::string& joint_name, std::vector<std::string>& taken);
// `name` with every control character (below 0x20, and DEL) replaced by `with`.
std::string replace_control_characters(std::string name, char with = '_');

// The local rotation a joint's rotation channel values (radians, in channel order)
// describe, channel frame included.
Quat channel_rotation(const Joint& joint, std::span<const double> rotation_radians);
// The same from the sines and cosines of half of each angle (half_angle_sincos in
// math.hpp), for readers that turn a whole row of channels into sines at once.
Quat channel_rotation(const Joint& joint, std::span<const double> half_sines, std::span<const double> half_cosines);

// What channel_rotation works out from a joint before any value: its rotation axes in
// composition order, the channel slot each reads, and its channel frame. Readers that turn
// many frames of one skeleton into rotations make one per joint, once.
struct ChannelRotationPlan {
  Axis axes[3] = {Axis::x, Axis::x, Axis::x};
  std::uint8_t slots[3] = {0, 0, 0};  // index into the joint's half sines and cosines
  std::uint8_t count = 0;
  bool framed = false;  // a channel frame other than the identity
  Quat frame = Quat::Identity();
};
// `slots`: how many rotation values the reader passes (channel_rotation's span size).
ChannelRotationPlan channel_rotation_plan(const Joint& joint, std::size_t slots = 3);
// The same result as channel_rotation(joint, half_sines, half_cosines), bit for bit.
inline Quat channel_rotation(const ChannelRotationPlan& plan, const double* half_sines, const double* half_cosines) {
  Quat m = Quat::Identity();
  for (std::size_t k = 0; k < plan.count; ++k)
    if (half_sines[plan.slots[k]] != 0.0) multiply_axis_rotation(m, plan.axes[k], half_sines[plan.slots[k]], half_cosines[plan.slots[k]]);
  if (!plan.framed) return m;
  return plan.frame * m * plan.frame.conjugate();
}

// The inverse: rotation channel values (radians, channel order) for a local rotation.
// Returns the angle between `local` and what the values describe (0 when the joint's
// channels can express it). `near` (same size) picks the solution closest to it.
double channel_values(const Joint& joint, const Quat& local, std::span<double> rotation_radians, std::span<const double> near = {});

}  // namespace mtk
