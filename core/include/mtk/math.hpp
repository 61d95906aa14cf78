#pragma once
// Rotation helpers shared by every format: axis rotations, Euler sequences in any order
// (and any subset of axes), and their decomposition back to angles.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <numbers>
#include <span>

namespace mtk {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Mat3 = Eigen::Matrix3d;

enum class Axis : unsigned char { x = 0, y = 1, z = 2 };

constexpr double degrees_to_radians(double degrees) { return degrees * (std::numbers::pi / 180.0); }
constexpr double radians_to_degrees(double radians) { return radians * (180.0 / std::numbers::pi); }

// Rotation by `radians` about a coordinate axis (right-handed, column vectors).
Quat axis_rotation(Axis axis, double radians);

// The proper rotation R minimizing sum |R from_i - to_i|^2 (Kabsch): a joint's rotation from
// where its children should be and where they are.
Quat best_rotation(std::span<const Vec3> from, std::span<const Vec3> to);

// R = R(axes[0], angles[0]) * R(axes[1], angles[1]) * ...: the first axis is the outermost,
// i.e. applied last to a column vector. This is the BVH reading of a channel list.
Quat compose_rotation(std::span<const Axis> axes, std::span<const double> radians);

// q * R(axis, radians), written out: multiplying by an axis rotation touches only a few
// terms, and this runs once per channel per frame in every importer.
// `s` and `c` are the sine and cosine of half the angle.
inline void multiply_axis_rotation(Quat& q, Axis axis, double s, double c) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  switch (axis) {
    case Axis::x:
      q = Quat(w * c - x * s, x * c + w * s, y * c + z * s, z * c - y * s);
      break;
    case Axis::y:
      q = Quat(w * c - y * s, x * c - z * s, y * c + w * s, z * c + x * s);
      break;
    case Axis::z:
      q = Quat(w * c - z * s, x * c + y * s, y * c - x * s, z * c + w * s);
      break;
  }
}
inline void multiply_axis_rotation(Quat& q, Axis axis, double radians) {
  if (radians == 0.0) return;  // exact, and mocap files are full of zero channels
  double s, c;
  ::sincos(0.5 * radians, &s, &c);
  multiply_axis_rotation(q, axis, s, c);
}

// sines[i], cosines[i] = sin and cos of radians[i] / 2, for n angles: a whole row of a
// motion file's rotation channels at once, through glibc's vector math where it is (within
// 4 ulps of sincos; half the time of one call per channel).
void half_angle_sincos(const double* radians, double* sines, double* cosines, std::size_t n);

// Angles such that compose_rotation(axes, angles) == q, for 1 to 3 distinct axes.
// With fewer than three axes the rotation may not be representable; the return value is
// the angle (radians) between q and the rotation the angles describe, 0 when exact.
// When `near` is given, the solution equivalent to q closest to it is chosen (and angles
// are unwrapped towards it), so curves exported frame by frame stay continuous.
double decompose_rotation(const Quat& q, std::span<const Axis> axes, std::span<double> radians, std::span<const double> near = {});

// A joint's curve at once: the angles about three distinct axes (outermost first) of each of
// `rotations`, into `radians` (three per rotation). Each frame takes the solution nearest the
// frame before it, the first the one nearest `near_first` when given, as decompose_rotation
// chooses with `near`; the angles agree with it to a few ulps. The trigonometry runs on the
// C library's vector functions where it has them, several times the speed of one by one.
void decompose_rotation_track(std::span<const Quat> rotations, std::span<const Axis, 3> axes, std::span<double> radians,
                              std::span<const double> near_first = {});

// One joint's curve for decompose_rotation_tracks.
struct EulerTrack {
  const Quat* rotations = nullptr;  // rotations[r * stride] for r in [0, count): a joint's column
  std::size_t count = 0;            // of a frame-major Motion needs no copy
  std::size_t stride = 1;
  std::array<Axis, 3> axes{};          // three distinct axes, outermost first
  std::span<double> radians;           // three per rotation
  std::span<const double> near_first;  // empty, or three angles the first frame stays near
};

// Several joints' curves, each exactly as decompose_rotation_track solves it, faster than
// one after another: the frame-to-frame choices of up to four curves run interleaved.
void decompose_rotation_tracks(std::span<const EulerTrack> tracks);

// Angle in radians between two rotations (0..pi), insensitive to quaternion sign.
double rotation_distance(const Quat& a, const Quat& b);

}  // namespace mtk
