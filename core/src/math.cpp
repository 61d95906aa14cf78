#include <mtk/math.hpp>

#include "cpu_features.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#if MTK_HAVE_LIBMVEC
#include <emmintrin.h>
// glibc's vector math (libmvec), two lanes in SSE registers: callable from any x86-64 code,
// the library picks its SSE4 or AVX kernels itself. Within 4 ulps of the scalar functions.
extern "C" __m128d _ZGVbN2vv_atan2(__m128d y, __m128d x);
extern "C" __m128d _ZGVbN2v_asin(__m128d x);
extern "C" __m128d _ZGVbN2v_sin(__m128d x);
extern "C" __m128d _ZGVbN2v_cos(__m128d x);
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
// Eight lanes, for CPUs with AVX-512 (checked at run time; called only from code compiled
// for it): the Euler solves of whole curves take a third of the time of two lanes, and
// the importers' sines of whole rows of channels half. GCC only: Clang 14 passes the
// second __m512d of atan2 elsewhere than libmvec reads it (at -O0, and with UBSan, every
// result was atan2(y, y)), so its builds keep the two lanes.
#define MTK_HAVE_LIBMVEC_AVX512 1
extern "C" [[gnu::target("avx512f")]] __m512d _ZGVeN8vv_atan2(__m512d y, __m512d x);
extern "C" [[gnu::target("avx512f")]] __m512d _ZGVeN8v_asin(__m512d x);
extern "C" [[gnu::target("avx512f")]] __m512d _ZGVeN8v_sin(__m512d x);
extern "C" [[gnu::target("avx512f")]] __m512d _ZGVeN8v_cos(__m512d x);
#endif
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
// the one nearest (n0, n1, n2), each angle unwrapped towards it. On scalars, not arrays:
// the track loop carries the result to the next frame, and an array went through memory
// in pieces the CPU could not forward (a stall in every frame's chain).
[[gnu::always_inline]] inline void choose_near(double& t0, double& t1, double& t2, double n0, double n1, double n2) {
  const double a0 = wrap_near(t0 + pi, n0), a1 = wrap_near(pi - t1, n1), a2 = wrap_near(t2 + pi, n2);
  const double alternative = std::abs(a0 - n0) + std::abs(a1 - n1) + std::abs(a2 - n2);
  t0 = wrap_near(t0, n0);
  t1 = wrap_near(t1, n1);
  t2 = wrap_near(t2, n2);
  if (alternative < std::abs(t0 - n0) + std::abs(t1 - n1) + std::abs(t2 - n2)) {
    t0 = a0;
    t1 = a1;
    t2 = a2;
  }
}

#if MTK_HAVE_LIBMVEC_AVX512
// Whole 8-lane groups of atan2 and asin; returns how many values it did.
[[gnu::target("avx512f")]] std::size_t atan2_many_avx512(const double* y, const double* x, double* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(out + i, _ZGVeN8vv_atan2(_mm512_loadu_pd(y + i), _mm512_loadu_pd(x + i)));
  return i;
}
[[gnu::target("avx512f")]] std::size_t asin_many_avx512(const double* x, double* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(out + i, _ZGVeN8v_asin(_mm512_loadu_pd(x + i)));
  return i;
}
[[gnu::target("avx512f")]] std::size_t half_angle_sincos_avx512(const double* radians, double* sines, double* cosines, std::size_t n) {
  std::size_t i = 0;
  const __m512d half = _mm512_set1_pd(0.5);
  for (; i + 8 <= n; i += 8) {
    const __m512d h = _mm512_mul_pd(half, _mm512_loadu_pd(radians + i));
    _mm512_storeu_pd(sines + i, _ZGVeN8v_sin(h));
    _mm512_storeu_pd(cosines + i, _ZGVeN8v_cos(h));
  }
  return i;
}
#endif

// out[i] = atan2(y[i], x[i]) and asin(x[i]) over whole arrays.
void atan2_many(const double* y, const double* x, double* out, std::size_t n) {
  std::size_t i = 0;
#if MTK_HAVE_LIBMVEC_AVX512
  if (cpu::has_avx512()) i = atan2_many_avx512(y, x, out, n);
#endif
#if MTK_HAVE_LIBMVEC
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(out + i, _ZGVbN2vv_atan2(_mm_loadu_pd(y + i), _mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::atan2(y[i], x[i]);
}
void asin_many(const double* x, double* out, std::size_t n) {
  std::size_t i = 0;
#if MTK_HAVE_LIBMVEC_AVX512
  if (cpu::has_avx512()) i = asin_many_avx512(x, out, n);
#endif
#if MTK_HAVE_LIBMVEC
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(out + i, _ZGVbN2v_asin(_mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::asin(x[i]);
}

}  // namespace

void half_angle_sincos(const double* radians, double* sines, double* cosines, std::size_t n) {
  std::size_t i = 0;
#if MTK_HAVE_LIBMVEC_AVX512
  if (cpu::has_avx512()) i = half_angle_sincos_avx512(radians, sines, cosines, n);
#endif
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

Quat best_rotation(std::span<const Vec3> from, std::span<const Vec3> to) {
  Mat3 h = Mat3::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) h += from[i] * to[i].transpose();
  Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 v = svd.matrixV(), u = svd.matrixU();
  Mat3 fix = Mat3::Identity();
  fix(2, 2) = (v * u.transpose()).determinant() < 0 ? -1 : 1;
  return Quat(Mat3(v * fix * u.transpose())).normalized();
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
    choose_near(t[0], t[1], t[2], near[0], near[1], near[2]);
  } else if (near.size() == n) {
    for (std::size_t a = 0; a < n; ++a) t[a] = wrap_near(t[a], near[a]);
  }
  for (std::size_t a = 0; a < n; ++a) radians[a] = t[a];
  if (n == 3) return 0.0;
  return rotation_distance(q, compose_rotation(axes, std::span<const double>(radians.data(), n)));
}

namespace {

constexpr std::size_t interleaved_tracks = 4;

// Up to four tracks of decompose_rotation_tracks, in blocks of frames small enough for L1:
// the matrix terms and the vectorised trigonometry track by track, then the continuity
// choices frame after frame with the tracks' chains interleaved. Each chain (the angles
// unwrapped near the frame before, the nearer of two solutions picked) is a string of
// dependent steps; one track alone left the core waiting on it.
void decompose_track_group(std::span<const EulerTrack> tracks) {
  constexpr std::size_t group = interleaved_tracks, block = 128;
  struct State {
    int i, j, k;
    alignas(64) double sin_middle[block], y0[block], x0[block], y2[block], x2[block], t0[block], t1[block], t2[block];
    std::array<double, 3> previous{};
    bool have_near = false;
  };
  assert(tracks.size() <= group);
  State states[group];
  std::size_t frames = 0;
  for (std::size_t g = 0; g < tracks.size(); ++g) {
    const EulerTrack& track = tracks[g];
    assert(track.radians.size() == 3 * track.count && (track.near_first.empty() || track.near_first.size() == 3));
    State& state = states[g];
    state.i = index(track.axes[0]);
    state.j = index(track.axes[1]);
    state.k = index(track.axes[2]);
    assert(state.i != state.j && state.j != state.k && state.i != state.k);
    state.have_near = track.near_first.size() == 3;
    if (state.have_near) std::copy(track.near_first.begin(), track.near_first.end(), state.previous.begin());
    frames = std::max(frames, track.count);
  }
  for (std::size_t begin = 0; begin < frames; begin += block) {
    std::size_t counts[group] = {};
    std::size_t longest = 0;
    for (std::size_t g = 0; g < tracks.size(); ++g) {
      const EulerTrack& track = tracks[g];
      State& st = states[g];
      const std::size_t count = track.count > begin ? std::min(block, track.count - begin) : 0;
      counts[g] = count;
      longest = std::max(longest, count);
      // The axes as constants: only the five terms used are computed, and the matrix stays
      // in registers (indexed at run time it went through the stack, frame after frame).
      auto terms = [&]<int I, int J, int K>(std::integer_sequence<int, I, J, K>) {
        constexpr double s = ((J - I + 3) % 3 == 1) ? 1.0 : -1.0;  // as in tait_bryan
        for (std::size_t r = 0; r < count; ++r) {
          const Mat3 m = track.rotations[(begin + r) * track.stride].normalized().toRotationMatrix();
          st.sin_middle[r] = std::clamp(s * m(I, K), -1.0, 1.0);
          st.y0[r] = -s * m(J, K);
          st.x0[r] = m(K, K);
          st.y2[r] = -s * m(I, J);
          st.x2[r] = m(I, I);
        }
      };
      switch (3 * st.i + st.j) {  // k is the remaining axis
        case 1:
          terms(std::integer_sequence<int, 0, 1, 2>{});
          break;
        case 2:
          terms(std::integer_sequence<int, 0, 2, 1>{});
          break;
        case 3:
          terms(std::integer_sequence<int, 1, 0, 2>{});
          break;
        case 5:
          terms(std::integer_sequence<int, 1, 2, 0>{});
          break;
        case 6:
          terms(std::integer_sequence<int, 2, 0, 1>{});
          break;
        default:
          terms(std::integer_sequence<int, 2, 1, 0>{});
      }
      asin_many(st.sin_middle, st.t1, count);
      atan2_many(st.y0, st.x0, st.t0, count);
      atan2_many(st.y2, st.x2, st.t2, count);
    }
    for (std::size_t r = 0; r < longest; ++r)
      for (std::size_t g = 0; g < tracks.size(); ++g) {
        if (r >= counts[g]) continue;
        State& st = states[g];
        double t0 = st.t0[r], t1 = st.t1[r], t2 = st.t2[r];
        // Gimbal lock (rare) takes the scalar path.
        if (std::abs(st.sin_middle[r]) >= 1.0 - 1e-12) [[unlikely]] {
          const std::array<double, 3> t =
              tait_bryan(tracks[g].rotations[(begin + r) * tracks[g].stride].normalized().toRotationMatrix(), st.i, st.j, st.k);
          t0 = t[0];
          t1 = t[1];
          t2 = t[2];
        }
        if (st.have_near) choose_near(t0, t1, t2, st.previous[0], st.previous[1], st.previous[2]);
        st.previous = {t0, t1, t2};
        st.have_near = true;
        double* out = tracks[g].radians.data() + 3 * (begin + r);
        out[0] = t0;
        out[1] = t1;
        out[2] = t2;
      }
  }
}

}  // namespace

void decompose_rotation_tracks(std::span<const EulerTrack> tracks) {
  for (std::size_t first = 0; first < tracks.size(); first += interleaved_tracks)
    decompose_track_group(tracks.subspan(first, std::min(interleaved_tracks, tracks.size() - first)));
}

void decompose_rotation_track(std::span<const Quat> rotations, std::span<const Axis, 3> axes, std::span<double> radians,
                              std::span<const double> near_first) {
  const EulerTrack track{rotations.data(), rotations.size(), 1, {axes[0], axes[1], axes[2]}, radians, near_first};
  decompose_track_group(std::span<const EulerTrack>(&track, 1));
}

}  // namespace mtk
