#pragma once
// Counter-based random numbers: every stream is derived from (seed, purpose, index), so the
// noise of a sequence does not depend on which thread draws it or in which order.

#include "params.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>

namespace mtk::vrnn {

// The purposes random streams are drawn for.
enum : std::uint64_t {
  stream_training_noise = 1,
  stream_generation_noise = 2,
  stream_init = 3,
  stream_shuffle = 4,
  stream_split = 5,
  stream_validation_noise = 6,
  stream_starts = 7,
  stream_sampling = 8,
  stream_controls = 9,
  stream_actions = 10
};

// SplitMix64 (Steele et al.): a small, well-distributed 64-bit generator.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  Random(std::uint64_t seed, std::uint64_t stream, std::uint64_t index)
      : state_(mix(mix(seed ^ 0x9e3779b97f4a7c15ULL) ^ mix(stream + 0x632be59bd9b4e019ULL) ^ (index * 0xd1b54a32d192ed03ULL))) {}

  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix(state_);
  }
  // Uniform in (0, 1).
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53; }
  // Standard normal by Box-Muller (both values used).
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double r = std::sqrt(-2.0 * std::log(uniform()));
    double a = 2.0 * std::numbers::pi * uniform();
    spare_ = r * std::sin(a);
    have_spare_ = true;
    return r * std::cos(a);
  }

 private:
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
  double spare_ = 0;
  bool have_spare_ = false;
};

// Standard normal noise filling `out`, from the counter-based generator: uniform
// pairs, then Box-Muller vectorised.
template <class S>
void fill_normal(Matrix<S>& out, Random& rng) {
  const Eigen::Index n = out.size(), half = (n + 1) / 2;
  Eigen::Array<S, Eigen::Dynamic, 1> u1(half), u2(half);
  for (Eigen::Index i = 0; i < half; ++i) {
    u1(i) = static_cast<S>(rng.uniform());
    u2(i) = static_cast<S>(rng.uniform());
  }
  Eigen::Array<S, Eigen::Dynamic, 1> r = (S(-2) * u1.log()).sqrt(), a = S(2 * std::numbers::pi) * u2;
  Eigen::Array<S, Eigen::Dynamic, 1> c = r * a.cos(), s = r * a.sin();
  S* data = out.data();
  for (Eigen::Index i = 0; i < half; ++i) {
    data[2 * i] = c(i);
    if (2 * i + 1 < n) data[2 * i + 1] = s(i);
  }
}

}  // namespace mtk::vrnn
