#include <mtk/math.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>

namespace mtk {

namespace {

constexpr double pi = std::numbers::pi;

int index(Axis a) { return static_cast<int>(a); }

// Angle of a rotation known to be about coordinate axis `i`.
double angle_about(const Mat3& m, int i) {
  int j = (i + 1) % 3;
  int k = (i + 2) % 3;
  return std::atan2(m(k, j), m(j, j));
}

// Tait-Bryan decomposition of m = R_i(t0) R_j(t1) R_k(t2) for distinct i, j, k.
std::array<double, 3> tait_bryan(const Mat3& m, int i, int j, int k) {
  // +1 when (i, j, k) is a cyclic permutation of (x, y, z).
  double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  double sin_middle = std::clamp(s * m(i, k), -1.0, 1.0);
  std::array<double, 3> t{};
  t[1] = std::asin(sin_middle);
  if (std::abs(sin_middle) < 1.0 - 1e-12) {
    t[0] = std::atan2(-s * m(j, k), m(k, k));
    t[2] = std::atan2(-s * m(i, j), m(i, i));
  } else {
    // Gimbal lock: only t0 + t2 (or t0 - t2) is defined; put it all in t0.
    t[2] = 0.0;
    Mat3 rj = axis_rotation(static_cast<Axis>(j), t[1]).toRotationMatrix();
    t[0] = angle_about(m * rj.transpose(), i);
  }
  return t;
}

double wrap_near(double angle, double target) {
  double d = angle - target;
  // remainder() costs as much as the rest of a decomposition. Within [-pi, pi] it returns d
  // itself, and within one more turn d -/+ 2 pi, which is exact there (Sterbenz): frame-to-
  // frame angles and the other Euler solution nearly always fall in those ranges.
  if (d > pi)
    d = d <= 3.0 * pi ? d - 2.0 * pi : std::remainder(d, 2.0 * pi);
  else if (d < -pi)
    d = d >= -3.0 * pi ? d + 2.0 * pi : std::remainder(d, 2.0 * pi);
  return target + d;
}

}  // namespace

Quat axis_rotation(Axis axis, double radians) {
  double h = 0.5 * radians;
  double s = std::sin(h);
  double c = std::cos(h);
  switch (axis) {
    case Axis::x:
      return Quat(c, s, 0, 0);
    case Axis::y:
      return Quat(c, 0, s, 0);
    case Axis::z:
      return Quat(c, 0, 0, s);
  }
  return Quat::Identity();
}

Quat compose_rotation(std::span<const Axis> axes, std::span<const double> radians) {
  assert(axes.size() == radians.size());
  Quat q = Quat::Identity();
  for (std::size_t n = 0; n < axes.size(); ++n) multiply_axis_rotation(q, axes[n], radians[n]);
  return q;
}

double rotation_distance(const Quat& a, const Quat& b) {
  // atan2 of the relative rotation keeps full precision for tiny angles (acos does not).
  Quat r = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(r.vec().norm(), std::abs(r.w()));
}

double decompose_rotation(const Quat& q, std::span<const Axis> axes, std::span<double> radians, std::span<const double> near) {
  const std::size_t n = axes.size();
  assert(n >= 1 && n <= 3 && radians.size() == n);
  // Complete the axis list to three distinct axes; missing axes go innermost, where a
  // rotation built from the listed axes alone decomposes with zero angles.
  int order[3];
  bool used[3] = {false, false, false};
  for (std::size_t a = 0; a < n; ++a) {
    order[a] = index(axes[a]);
    used[order[a]] = true;
  }
  for (std::size_t a = n, next = 0; a < 3; ++a) {
    while (used[next]) ++next;
    order[a] = static_cast<int>(next);
    used[next] = true;
  }
  Mat3 m = q.normalized().toRotationMatrix();
  std::array<double, 3> t = tait_bryan(m, order[0], order[1], order[2]);

  if (n == 3 && near.size() == 3) {
    // The other solution of the same rotation; pick whichever lies closer to `near`.
    std::array<double, 3> alt{t[0] + pi, pi - t[1], t[2] + pi};
    auto distance = [&](std::array<double, 3>& s) {
      double sum = 0;
      for (int a = 0; a < 3; ++a) {
        s[a] = wrap_near(s[a], near[a]);
        sum += std::abs(s[a] - near[a]);
      }
      return sum;
    };
    if (distance(alt) < distance(t)) t = alt;
  } else if (near.size() == n) {
    for (std::size_t a = 0; a < n; ++a) t[a] = wrap_near(t[a], near[a]);
  }
  for (std::size_t a = 0; a < n; ++a) radians[a] = t[a];
  if (n == 3) return 0.0;
  return rotation_distance(q, compose_rotation(axes, std::span<const double>(radians.data(), n)));
}

char axis_letter(Axis axis) { return "XYZ"[index(axis)]; }

}  // namespace mtk
