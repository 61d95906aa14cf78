#include <mtk/math.hpp>
#include <mtk/signal.hpp>
#include <mtk/skeleton.hpp>

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <vector>

namespace mtk {
namespace {

const std::vector<std::vector<Axis>> all_orders = {
    {Axis::x, Axis::y, Axis::z}, {Axis::x, Axis::z, Axis::y}, {Axis::y, Axis::x, Axis::z},
    {Axis::y, Axis::z, Axis::x}, {Axis::z, Axis::x, Axis::y}, {Axis::z, Axis::y, Axis::x},
};

Eigen::Vector3d unit(Axis a) { return Eigen::Vector3d::Unit(static_cast<int>(a)); }

TEST(Math, AxisRotationMatchesAngleAxis) {
  for (Axis a : {Axis::x, Axis::y, Axis::z})
    for (double angle : {-3.0, -0.5, 0.0, 0.7, 2.9}) {
      Quat expected(Eigen::AngleAxisd(angle, unit(a)));
      EXPECT_LT(rotation_distance(axis_rotation(a, angle), expected), 1e-14);
    }
}

TEST(Math, ComposeIsFirstAxisOutermost) {
  // BVH "Zrotation Xrotation Yrotation" is Rz * Rx * Ry on column vectors.
  double z = 0.3, x = -1.1, y = 2.0;
  Axis axes[] = {Axis::z, Axis::x, Axis::y};
  double angles[] = {z, x, y};
  Mat3 expected =
      (Eigen::AngleAxisd(z, Vec3::UnitZ()) * Eigen::AngleAxisd(x, Vec3::UnitX()) * Eigen::AngleAxisd(y, Vec3::UnitY())).toRotationMatrix();
  EXPECT_TRUE(compose_rotation(axes, angles).toRotationMatrix().isApprox(expected, 1e-14));
}

TEST(Math, DecomposeInvertsComposeForEveryOrder) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.1, 3.1), middle(-1.5, 1.5);
  for (const auto& order : all_orders) {
    for (int trial = 0; trial < 200; ++trial) {
      double in[3] = {angle(rng), middle(rng), angle(rng)};
      Quat q = compose_rotation(order, in);
      double out[3];
      EXPECT_EQ(decompose_rotation(q, order, out), 0.0);
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(out[a], in[a], 1e-9);
    }
  }
}

TEST(Math, DecomposeHandlesGimbalLock) {
  for (const auto& order : all_orders) {
    for (double middle : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
      double in[3] = {0.4, middle, -0.3};
      Quat q = compose_rotation(order, in);
      double out[3];
      decompose_rotation(q, order, out);
      EXPECT_LT(rotation_distance(compose_rotation(order, out), q), 1e-7);
    }
  }
}

TEST(Math, DecomposeWithFewerAxesIsExactWhenRepresentable) {
  Axis two[] = {Axis::z, Axis::x};
  double in[] = {0.8, -0.4};
  double out[2];
  EXPECT_LT(decompose_rotation(compose_rotation(two, in), two, out), 1e-12);
  EXPECT_NEAR(out[0], 0.8, 1e-12);
  EXPECT_NEAR(out[1], -0.4, 1e-12);

  Axis one[] = {Axis::y};
  double single[] = {1.3};
  double got[1];
  EXPECT_LT(decompose_rotation(compose_rotation(one, single), one, got), 1e-12);
  EXPECT_NEAR(got[0], 1.3, 1e-12);
}

TEST(Math, DecomposeReportsWhatFewerAxesCannotHold) {
  Axis one[] = {Axis::x};
  double out[1];
  double residual = decompose_rotation(axis_rotation(Axis::y, 0.5), one, out);
  EXPECT_NEAR(residual, 0.5, 1e-9);
}

TEST(Math, NearPicksTheContinuousSolution) {
  // Frame after frame, a rotation passing 180 degrees must not jump by 360.
  Axis order[] = {Axis::z, Axis::y, Axis::x};
  double previous[3] = {3.1, 0.2, 0.1};
  double next_in[3] = {3.2, 0.2, 0.1};  // beyond pi
  double out[3];
  decompose_rotation(compose_rotation(order, next_in), order, out, previous);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(out[a], next_in[a], 1e-9);
}

TEST(Math, TrackDecompositionMatchesOneByOneAndStaysContinuous) {
  // A curve that winds past 180 degrees on every axis, passes through gimbal lock, and has
  // an odd length (the vector path works in pairs): the whole-track solve must give what
  // decompose_rotation gives frame by frame, and consecutive frames must not jump.
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (const auto& order : all_orders) {
    const std::array<Axis, 3> axes{order[0], order[1], order[2]};
    const int frames = 601;
    std::vector<Quat> track(frames);
    for (int f = 0; f < frames; ++f) {
      double in[3] = {0.02 * f + noise(rng), 1.4 * std::sin(0.01 * f), -0.015 * f + noise(rng)};
      if (f == 300) in[1] = std::numbers::pi / 2;  // exactly locked
      track[static_cast<std::size_t>(f)] = compose_rotation(order, in);
    }
    std::vector<double> whole(3 * frames);
    decompose_rotation_track(track, axes, whole);
    double previous[3];
    for (int f = 0; f < frames; ++f) {
      double one[3];
      decompose_rotation(track[static_cast<std::size_t>(f)], order, one,
                         f > 0 ? std::span<const double>(previous) : std::span<const double>());
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(whole[3 * f + a], one[a], 1e-12) << "frame " << f << " axis " << a;
        if (f > 0 && f != 300 && f != 301) {
          EXPECT_LT(std::abs(whole[3 * f + a] - previous[a]), 0.2) << "frame " << f;
        }
      }
      EXPECT_LT(rotation_distance(compose_rotation(order, std::span<const double>(&whole[3 * f], 3)), track[static_cast<std::size_t>(f)]),
                1e-9);
      std::copy(std::begin(one), std::end(one), previous);
    }
  }
}

TEST(Math, TrackDecompositionStartsNearTheGivenAngles) {
  const std::array<Axis, 3> axes{Axis::z, Axis::y, Axis::x};
  double in[3] = {3.2, 0.2, 0.1};  // beyond pi: near (3.1, 0.2, 0.1) it is not wrapped to -3.08
  std::vector<Quat> track{compose_rotation(axes, in)};
  std::vector<double> out(3);
  const double near[3] = {3.1, 0.2, 0.1};
  decompose_rotation_track(track, axes, out, near);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(out[static_cast<std::size_t>(a)], in[a], 1e-9);
}

// The BVH writer solves four joints' curves together, read in place from a frame-major
// motion (a stride): each must be exactly what it is solved alone, whatever its length
// (past the 128-frame blocks or none at all), axis order and starting angles.
TEST(Math, TracksSolvedTogetherEqualEachSolvedAlone) {
  const std::array<std::array<Axis, 3>, 6> orders{{{Axis::z, Axis::y, Axis::x},
                                                   {Axis::z, Axis::x, Axis::y},
                                                   {Axis::x, Axis::y, Axis::z},
                                                   {Axis::y, Axis::x, Axis::z},
                                                   {Axis::x, Axis::z, Axis::y},
                                                   {Axis::y, Axis::z, Axis::x}}};
  const std::array<std::size_t, 6> lengths{300, 1, 129, 0, 257, 300};
  constexpr std::size_t joints = 6, frames = 300;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Quat> motion(frames * joints);  // frame-major, as Motion stores rotations
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t j = 0; j < joints; ++j) {
      double in[3] = {0.05 * double(f) + noise(rng), 1.5 * std::sin(0.02 * double(f + j)), -0.04 * double(f) + noise(rng)};
      if (f == 140 && j == 4) in[1] = std::numbers::pi / 2;  // gimbal lock inside a group
      motion[f * joints + j] = compose_rotation(orders[j], in);
    }
  const double near[3] = {6.0, 0.1, -6.5};  // a turn away: the first frames unwrap towards it
  std::vector<std::vector<double>> together(joints);
  std::vector<EulerTrack> tracks;
  for (std::size_t j = 0; j < joints; ++j) {
    together[j].assign(3 * lengths[j], 0.0);
    tracks.push_back(EulerTrack{motion.data() + j, lengths[j], joints, orders[j], together[j],
                                j % 2 ? std::span<const double>(near) : std::span<const double>()});
  }
  decompose_rotation_tracks(tracks);
  for (std::size_t j = 0; j < joints; ++j) {
    std::vector<Quat> column(lengths[j]);
    for (std::size_t f = 0; f < lengths[j]; ++f) column[f] = motion[f * joints + j];
    std::vector<double> alone(3 * lengths[j]);
    decompose_rotation_track(column, orders[j], alone, j % 2 ? std::span<const double>(near) : std::span<const double>());
    for (std::size_t i = 0; i < alone.size(); ++i) ASSERT_EQ(together[j][i], alone[i]) << "joint " << j << " value " << i;
    if (j % 2 && lengths[j] > 0) {
      EXPECT_GT(together[j][0], 3.0) << "joint " << j << " did not start near the given angles";
    }
  }
}

TEST(Math, MultiplyAxisRotationMatchesQuaternionProduct) {
  Quat q = Quat(0.3, -0.2, 0.9, 0.1).normalized();
  for (Axis a : {Axis::x, Axis::y, Axis::z}) {
    Quat expected = q * axis_rotation(a, 0.77);
    Quat got = q;
    multiply_axis_rotation(got, a, 0.77);
    EXPECT_LT((got.coeffs() - expected.coeffs()).norm(), 1e-15);
  }
}

TEST(Math, HalfAngleSinesOfAWholeRowMatchSincosWithinUlps) {
  // Odd lengths exercise the scalar tail after the vector pairs; angles of mocap rows reach
  // past a turn either way, and zero must stay exactly zero.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-20.0, 20.0);
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{93}, std::size_t{1001}}) {
    std::vector<double> radians(n), sines(n), cosines(n);
    for (double& r : radians) r = angle(rng);
    if (n > 2) radians[1] = 0.0, radians[2] = -1e-300;
    half_angle_sincos(radians.data(), sines.data(), cosines.data(), n);
    for (std::size_t i = 0; i < n; ++i) {
      double s, c;
      ::sincos(0.5 * radians[i], &s, &c);
      EXPECT_NEAR(sines[i], s, 4 * std::numeric_limits<double>::epsilon()) << radians[i];
      EXPECT_NEAR(cosines[i], c, 4 * std::numeric_limits<double>::epsilon()) << radians[i];
    }
    if (n > 2) {
      EXPECT_EQ(sines[1], 0.0);
      EXPECT_EQ(cosines[1], 1.0);
    }
  }
}

TEST(Math, ChannelRotationFromHalfAngleSinesEqualsItFromAngles) {
  // Both compositions (BVH's first-outermost, Acclaim's first-innermost about a channel frame).
  for (RotationComposition composition : {RotationComposition::first_outermost, RotationComposition::first_innermost}) {
    Joint joint;
    joint.channels = {Channel::tx, Channel::rz, Channel::rx, Channel::ry};
    joint.composition = composition;
    if (composition == RotationComposition::first_innermost) joint.channel_frame = Quat(0.9, 0.1, -0.3, 0.2).normalized();
    const double radians[3] = {0.4, -2.5, 7.1};
    double sines[3], cosines[3];
    half_angle_sincos(radians, sines, cosines, 3);
    const Quat from_angles = channel_rotation(joint, radians);
    const Quat from_sines = channel_rotation(joint, sines, cosines);
    EXPECT_LT((from_angles.coeffs() - from_sines.coeffs()).norm(), 1e-15);
  }
}

// What every benchmark reports of its repeated timings.
TEST(Statistics, MedianOfOddEvenAndNoValues) {
  EXPECT_EQ(median({3, 1, 2}), 2);
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(median({7}), 7);
  EXPECT_EQ(median({}), 0);
}

}  // namespace
}  // namespace mtk
