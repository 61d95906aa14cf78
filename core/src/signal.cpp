#include <mtk/error.hpp>
#include <mtk/signal.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mtk {

Eigen::MatrixXd motion_channels(const Motion& motion) {
  const int frames = motion.frame_count();
  const int tracks = static_cast<int>(motion.translated_joints().size());
  const int joints = motion.joint_count();
  Eigen::MatrixXd out(frames, 3 * tracks + 4 * joints);
  for (int f = 0; f < frames; ++f) {
    for (int t = 0; t < tracks; ++t) out.block<1, 3>(f, 3 * t) = motion.translation(f, t).transpose();
    for (int j = 0; j < joints; ++j) {
      Quat q = motion.rotation(f, j);
      if (f > 0) {
        const int c = 3 * tracks + 4 * j;
        Eigen::Vector4d previous = out.block<1, 4>(f - 1, c).transpose();
        if (previous.dot(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z())) < 0) q.coeffs() = -q.coeffs();
      }
      out.block<1, 4>(f, 3 * tracks + 4 * j) << q.w(), q.x(), q.y(), q.z();
    }
  }
  return out;
}

void set_motion_channels(Motion& motion, const Eigen::MatrixXd& channels) {
  const int tracks = static_cast<int>(motion.translated_joints().size());
  for (int f = 0; f < motion.frame_count(); ++f) {
    for (int t = 0; t < tracks; ++t) motion.translation(f, t) = channels.block<1, 3>(f, 3 * t).transpose();
    for (int j = 0; j < motion.joint_count(); ++j) {
      const int c = 3 * tracks + 4 * j;
      Quat q(channels(f, c), channels(f, c + 1), channels(f, c + 2), channels(f, c + 3));
      double n = q.norm();
      motion.rotation(f, j) = n > 0 ? Quat(q.coeffs() / n) : Quat::Identity();
    }
  }
}

std::vector<Biquad> butterworth_lowpass(int order, double cutoff_hz, double sample_hz) {
  if (order < 1 || order > 16) throw Error(ErrorCode::usage, "Butterworth order must be 1 to 16, got " + std::to_string(order));
  if (!(cutoff_hz > 0) || !(cutoff_hz < sample_hz / 2))
    throw Error(ErrorCode::usage, "cutoff must be between 0 and the Nyquist frequency (" + std::to_string(sample_hz / 2) + " Hz), got " +
                                      std::to_string(cutoff_hz) + " Hz");
  const double k = std::tan(std::numbers::pi * cutoff_hz / sample_hz);
  std::vector<Biquad> sections;
  // Pole pairs of the analog prototype at angles (2i+1) pi / (2 order) from the negative
  // real axis; each pair is a section of quality factor 1 / (2 cos angle).
  for (int i = 0; i < order / 2; ++i) {
    double angle = std::numbers::pi * (2 * i + 1) / (2.0 * order);
    double q = 1.0 / (2.0 * std::cos(angle));
    double norm = 1.0 / (1.0 + k / q + k * k);
    Biquad s;
    s.b0 = k * k * norm;
    s.b1 = 2 * s.b0;
    s.b2 = s.b0;
    s.a1 = 2 * (k * k - 1) * norm;
    s.a2 = (1 - k / q + k * k) * norm;
    sections.push_back(s);
  }
  if (order % 2) {
    Biquad s;  // the real pole: first order
    s.b0 = k / (1 + k);
    s.b1 = s.b0;
    s.a1 = (k - 1) / (k + 1);
    sections.push_back(s);
  }
  return sections;
}

double zero_phase_butterworth_gain(int order, double cutoff_hz, double sample_hz, double frequency_hz) {
  double r = std::tan(std::numbers::pi * frequency_hz / sample_hz) / std::tan(std::numbers::pi * cutoff_hz / sample_hz);
  return 1.0 / (1.0 + std::pow(r, 2 * order));
}

namespace {

// One pass through the cascade along the columns of x (x.col(t) holds sample t of every
// signal), forwards or backwards, each section starting in the steady state of its first
// sample. The signals run side by side so the recurrences vectorize across them.
void pass(const std::vector<Biquad>& sections, Eigen::ArrayXXd& x, bool backward) {
  const Eigen::Index n = x.cols();
  if (n == 0) return;
  Eigen::ArrayXd level = x.col(backward ? n - 1 : 0);
  Eigen::ArrayXd y0, z1, z2, in, out;
  for (const Biquad& s : sections) {
    const double gain = (s.b0 + s.b1 + s.b2) / (1 + s.a1 + s.a2);
    y0 = gain * level;
    z2 = s.b2 * level - s.a2 * y0;
    z1 = s.b1 * level - s.a1 * y0 + z2;
    for (Eigen::Index k = 0; k < n; ++k) {
      auto sample = x.col(backward ? n - 1 - k : k);
      in = sample;
      out = s.b0 * in + z1;
      z1 = s.b1 * in - s.a1 * out + z2;
      z2 = s.b2 * in - s.a2 * out;
      sample = out;
    }
    level = y0;
  }
}

}  // namespace

void filtfilt(const std::vector<Biquad>& sections, Eigen::MatrixXd& columns, double sample_hz, double cutoff_hz) {
  const Eigen::Index n = columns.rows();
  if (n < 2) return;
  // A few periods of the cutoff, so the reflected edge settles before the real signal.
  const Eigen::Index wanted = std::max<Eigen::Index>(3 * (2 * static_cast<Eigen::Index>(sections.size()) + 1),
                                                     static_cast<Eigen::Index>(std::ceil(2 * sample_hz / cutoff_hz)));
  const Eigen::Index pad = std::min(n - 1, wanted);
  // Transposed and padded by odd reflection at both ends: one column per sample.
  Eigen::ArrayXXd x(columns.cols(), n + 2 * pad);
  x.middleCols(pad, n) = columns.transpose().array();
  const Eigen::ArrayXd first = columns.row(0).transpose().array(), last = columns.row(n - 1).transpose().array();
  for (Eigen::Index i = 0; i < pad; ++i) {
    x.col(i) = 2 * first - columns.row(pad - i).transpose().array();
    x.col(pad + n + i) = 2 * last - columns.row(n - 2 - i).transpose().array();
  }
  pass(sections, x, false);
  pass(sections, x, true);
  columns = x.middleCols(pad, n).transpose().matrix();
}

void savitzky_golay(Eigen::MatrixXd& columns, int window, int order) {
  if (window < 1 || window % 2 == 0) throw Error(ErrorCode::usage, "Savitzky-Golay window must be odd, got " + std::to_string(window));
  if (order < 0 || order >= window)
    throw Error(ErrorCode::usage,
                "Savitzky-Golay order must be below the window (" + std::to_string(window) + "), got " + std::to_string(order));
  if (columns.rows() < window)
    throw Error(ErrorCode::usage, "Savitzky-Golay window " + std::to_string(window) + " is longer than the clip (" +
                                      std::to_string(columns.rows()) + " frames)");
  const int h = window / 2;
  // Least-squares projection onto polynomials of `order` over positions -h..h (scaled to
  // [-1, 1] for conditioning): row r gives the smoothed value at position r - h.
  Eigen::MatrixXd a(window, order + 1);
  for (int r = 0; r < window; ++r) {
    double t = h > 0 ? static_cast<double>(r - h) / h : 0.0;
    double p = 1;
    for (int c = 0; c <= order; ++c, p *= t) a(r, c) = p;
  }
  Eigen::MatrixXd projection = a * (a.transpose() * a).ldlt().solve(a.transpose());
  const Eigen::Index n = columns.rows();
  Eigen::MatrixXd out(columns.rows(), columns.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index start = std::clamp<Eigen::Index>(i - h, 0, n - window);
    Eigen::Index row = i - start;  // position of i inside its window
    out.row(i) = projection.row(row) * columns.middleRows(start, window);
  }
  columns = std::move(out);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t n = v.size(), middle = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(middle), v.end());
  const double upper = v[middle];
  if (n % 2) return upper;
  return 0.5 * (*std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(middle)) + upper);
}

}  // namespace mtk
