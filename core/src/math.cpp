#include <mtk/math.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>

#if MTK_HAVE_LIBMVEC
#include <emmintrin.h>
// glibc's vector math (libmvec), two lanes in SSE registers: callable from any x86-64 code,
// the library picks its SSE4 or AVX kernels itself. Within 4 ulps of the scalar functions.
extern "C" __m128d _ZGVbN2vv_atan2(__m128d y, __m128d x);
extern "C" __m128d _ZGVbN2v_asin(__m128d x);
extern "C" __m128d _ZGVbN2v_sin(__m128d x);
extern "C" __m128d _ZGVbN2v_cos(__m128d x);
#endif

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

// Of the two Tait-Bryan solutions of one rotation, (t0, t1, t2) and (t0 + pi, pi - t1, t2 + pi),
// the one nearest `near`, each angle unwrapped towards it.
void choose_near(std::array<double, 3>& t, std::span<const double> near) {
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
}

// out[i] = atan2(y[i], x[i]) and asin(x[i]) over whole arrays.
void atan2_many(const double* y, const double* x, double* out, std::size_t n) {
  std::size_t i = 0;
#if MTK_HAVE_LIBMVEC
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(out + i, _ZGVbN2vv_atan2(_mm_loadu_pd(y + i), _mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::atan2(y[i], x[i]);
}
void asin_many(const double* x, double* out, std::size_t n) {
  std::size_t i = 0;
#if MTK_HAVE_LIBMVEC
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(out + i, _ZGVbN2v_asin(_mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::asin(x[i]);
}

}  // namespace

void half_angle_sincos(const double* radians, double* sines, double* cosines, std::size_t n) {
  std::size_t i = 0;
#if MTK_HAVE_LIBMVEC
  const __m128d half = _mm_set1_pd(0.5);
  for (; i + 2 <= n; i += 2) {
    const __m128d h = _mm_mul_pd(half, _mm_loadu_pd(radians + i));
    _mm_storeu_pd(sines + i, _ZGVbN2v_sin(h));
    _mm_storeu_pd(cosines + i, _ZGVbN2v_cos(h));
  }
#endif
  for (; i < n; ++i) ::sincos(0.5 * radians[i], &sines[i], &cosines[i]);
}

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
    choose_near(t, near);
  } else if (near.size() == n) {
    for (std::size_t a = 0; a < n; ++a) t[a] = wrap_near(t[a], near[a]);
  }
  for (std::size_t a = 0; a < n; ++a) radians[a] = t[a];
  if (n == 3) return 0.0;
  return rotation_distance(q, compose_rotation(axes, std::span<const double>(radians.data(), n)));
}

void decompose_rotation_track(std::span<const Quat> rotations, std::span<const Axis, 3> axes, std::span<double> radians,
                              std::span<const double> near_first) {
  assert(radians.size() == 3 * rotations.size() && (near_first.empty() || near_first.size() == 3));
  const int i = index(axes[0]), j = index(axes[1]), k = index(axes[2]);
  assert(i != j && j != k && i != k);
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;  // as in tait_bryan
  // Blocks small enough to stay in L1: the matrix terms, then the three angle arrays.
  constexpr std::size_t block = 256;
  alignas(16) double sin_middle[block], y0[block], x0[block], y2[block], x2[block];
  alignas(16) double t0[block], t1[block], t2[block];
  std::array<double, 3> previous{};
  bool have_near = near_first.size() == 3;
  if (have_near) std::copy(near_first.begin(), near_first.end(), previous.begin());
  for (std::size_t begin = 0; begin < rotations.size(); begin += block) {
    const std::size_t count = std::min(block, rotations.size() - begin);
    for (std::size_t r = 0; r < count; ++r) {
      const Mat3 m = rotations[begin + r].normalized().toRotationMatrix();
      sin_middle[r] = std::clamp(s * m(i, k), -1.0, 1.0);
      y0[r] = -s * m(j, k);
      x0[r] = m(k, k);
      y2[r] = -s * m(i, j);
      x2[r] = m(i, i);
    }
    asin_many(sin_middle, t1, count);
    atan2_many(y0, x0, t0, count);
    atan2_many(y2, x2, t2, count);
    // Continuity runs frame after frame; gimbal lock (rare) takes the scalar path.
    for (std::size_t r = 0; r < count; ++r) {
      std::array<double, 3> t{t0[r], t1[r], t2[r]};
      if (std::abs(sin_middle[r]) >= 1.0 - 1e-12) t = tait_bryan(rotations[begin + r].normalized().toRotationMatrix(), i, j, k);
      if (have_near) choose_near(t, previous);
      previous = t;
      have_near = true;
      std::copy(t.begin(), t.end(), radians.begin() + static_cast<std::ptrdiff_t>(3 * (begin + r)));
    }
  }
}

char axis_letter(Axis axis) { return "XYZ"[index(axis)]; }

}  // namespace mtk
