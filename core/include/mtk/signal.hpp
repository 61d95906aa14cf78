#pragma once
// Signal processing on motion: the clip's continuous channels as a matrix, zero-phase
// Butterworth filtering and Savitzky-Golay smoothing.

#include <mtk/motion.hpp>

#include <Eigen/Core>

#include <vector>

namespace mtk {

// Frames x channels: each translation track (x, y, z), then each joint's rotation as a
// hemisphere-aligned quaternion (w, x, y, z): the continuous form smoothing needs.
Eigen::MatrixXd motion_channels(const Motion& motion);
// Writes such a matrix back; quaternions are renormalized.
void set_motion_channels(Motion& motion, const Eigen::MatrixXd& channels);

// One second-order section, transposed direct form II (a0 = 1).
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

// Digital Butterworth low-pass of `order` (1-16) by the bilinear transform with prewarping,
// as cascaded sections. Needs 0 < cutoff < sample_rate / 2.
std::vector<Biquad> butterworth_lowpass(int order, double cutoff_hz, double sample_hz);

// Magnitude of forward-backward filtering with that design at `frequency_hz`:
// 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2 order)).
double zero_phase_butterworth_gain(int order, double cutoff_hz, double sample_hz, double frequency_hz);

// Filters each column forward then backward (no phase shift). Edges: odd reflection of
// the signal about its end values, and each pass starts in the steady state of its first
// sample: a constant passes unchanged, and a ramp continues straight through the edge
// (off by a start-up transient of about 1e-6 of its range).
void filtfilt(const std::vector<Biquad>& sections, Eigen::MatrixXd& columns, double sample_hz, double cutoff_hz);

// Savitzky-Golay smoothing of each column: a polynomial of `order` fitted by least squares
// over `window` (odd) samples, evaluated at the centre; the first and last window/2 samples
// use the fit of the first and last window. Polynomials up to `order` pass unchanged.
// Needs order < window <= rows.
void savitzky_golay(Eigen::MatrixXd& columns, int window, int order);

// The median of the values (the mean of the middle two for an even count; 0 for none):
// what benchmarks report of repeated timings.
double median(std::vector<double> values);

}  // namespace mtk
