#include "evaluation.hpp"

#include "generate.hpp"
#include "training.hpp"

#include <mtk/fk.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <numbers>

namespace mtk::vrnn {

namespace {

double jerk(const std::vector<Vec3>& p, int frames) {
  double sum = 0;
  int n = 0;
  const double fps3 = feature_fps * feature_fps * feature_fps;
  for (int t = 3; t < frames; ++t)
    for (int j = 0; j < rig_joints; ++j) {
      auto at = [&](int f) { return p[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)]; };
      sum += ((at(t) - 3 * at(t - 1) + 3 * at(t - 2) - at(t - 3)) * fps3).norm();
      ++n;
    }
  return n ? sum / n : 0;
}

// Energy at >= 5 Hz and in all (DC excluded) of root-relative coordinates.
std::pair<double, double> spectrum(const std::vector<Vec3>& p, int frames) {
  double high = 0, total = 0;
  std::vector<double> signal(static_cast<std::size_t>(frames));
  for (int j = 1; j < rig_joints; ++j)
    for (int k = 0; k < 3; ++k) {
      double mean = 0;
      for (int t = 0; t < frames; ++t) {
        signal[static_cast<std::size_t>(t)] = p[static_cast<std::size_t>(t) * rig_joints + static_cast<std::size_t>(j)][k] - p[static_cast<std::size_t>(t) * rig_joints][k];
        mean += signal[static_cast<std::size_t>(t)] / frames;
      }
      for (int f = 1; f <= frames / 2; ++f) {
        double re = 0, im = 0;
        for (int t = 0; t < frames; ++t) {
          const double a = 2 * std::numbers::pi * f * t / frames, v = signal[static_cast<std::size_t>(t)] - mean;
          re += v * std::cos(a), im -= v * std::sin(a);
        }
        const double energy = re * re + im * im, hz = f * feature_fps / frames;
        total += energy;
        if (hz >= 5.0) high += energy;
      }
    }
  return {high, total};
}

std::pair<int, int> skating(const std::vector<Vec3>& p, int frames) {
  double floor = p[0].y();
  for (int j = 1; j < rig_joints; ++j) floor = std::min(floor, p[static_cast<std::size_t>(j)].y());
  int skate = 0, count = 0;
  for (int t = 1; t < frames; ++t)
    for (int j : {left_foot, left_toe, right_foot, right_toe}) {
      const Vec3& a = p[static_cast<std::size_t>(t) * rig_joints + static_cast<std::size_t>(j)];
      const Vec3& b = p[static_cast<std::size_t>(t - 1) * rig_joints + static_cast<std::size_t>(j)];
      const double speed = std::hypot(a.x() - b.x(), a.z() - b.z()) * feature_fps;
      ++count;
      if (a.y() - floor < 0.05 && speed > 0.5) ++skate;
    }
  return {skate, count};
}

Eigen::MatrixXd standardized_features(const Model& model, const std::vector<Vec3>& positions, int frames) {
  RigMotion rig;
  rig.positions = positions;
  const std::vector<double> f = compute_features(rig);
  Eigen::MatrixXd out(frames, feature_dims);
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < feature_dims; ++k)
      out(t, k) = (f[static_cast<std::size_t>(t) * feature_dims + static_cast<std::size_t>(k)] - model.mean[static_cast<std::size_t>(k)]) / model.stdev[static_cast<std::size_t>(k)];
  return out;
}

Eigen::MatrixXd sqrt_psd(const Eigen::MatrixXd& m) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m);
  return solver.eigenvectors() * solver.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * solver.eigenvectors().transpose();
}

double frechet_distance(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b) {
  auto moments = [](const std::vector<Eigen::MatrixXd>& windows, Eigen::VectorXd& mean, Eigen::MatrixXd& cov) {
    Eigen::Index rows = 0;
    for (const auto& w : windows) rows += w.rows();
    Eigen::MatrixXd all(rows, feature_dims);
    Eigen::Index at = 0;
    for (const auto& w : windows) all.middleRows(at, w.rows()) = w, at += w.rows();
    mean = all.colwise().mean().transpose();
    Eigen::MatrixXd centred = all.rowwise() - mean.transpose();
    cov = centred.transpose() * centred / std::max<double>(1, static_cast<double>(rows - 1));
  };
  Eigen::VectorXd ma, mb;
  Eigen::MatrixXd ca, cb;
  moments(a, ma, ca);
  moments(b, mb, cb);
  const Eigen::MatrixXd root_a = sqrt_psd(ca);
  const Eigen::MatrixXd cross = sqrt_psd(Eigen::MatrixXd(root_a * cb * root_a));
  return (ma - mb).squaredNorm() + ca.trace() + cb.trace() - 2 * cross.trace();
}

}  // namespace

MotionStatistics motion_statistics(const std::vector<std::vector<Vec3>>& positions, const std::vector<Eigen::MatrixXd>& features, int frames) {
  MotionStatistics s;
  double high = 0, total = 0;
  int skate = 0, feet = 0;
  for (const auto& p : positions) {
    s.jerk += jerk(p, frames) / static_cast<double>(positions.size());
    auto [h, t] = spectrum(p, frames);
    high += h, total += t;
    auto [k, c] = skating(p, frames);
    skate += k, feet += c;
  }
  s.high_frequency_share = total > 0 ? high / total : 0;
  s.foot_skating = feet ? static_cast<double>(skate) / feet : 0;
  double distance = 0;
  int pairs = 0;
  // Pairs (i, i + n/2) cover every window once and stay cheap for large n.
  const std::size_t n = features.size(), half = std::max<std::size_t>(1, n / 2);
  for (std::size_t i = 0; i + half < n; ++i) {
    distance += (features[i] - features[i + half]).rowwise().norm().mean();
    ++pairs;
  }
  s.diversity = pairs ? distance / pairs : 0;
  return s;
}

Evaluation evaluate(const Model& model, const Dataset& data, const EvaluationOptions& options) {
  Evaluation e;
  e.window = data.window;
  e.test_windows = static_cast<int>(data.test.size());
  e.smooth_hz = options.smooth_hz;
  const Matrix<float> test = window_matrix(data, data.test, model);
  const LossSummary loss = evaluate_loss(model, test, data.window, options.threads);
  e.reconstruction_per_frame = loss.reconstruction / data.window;
  e.kl_per_frame = loss.kl / data.window;
  e.negative_elbo = loss.reconstruction + loss.kl;

  std::vector<std::vector<Vec3>> real_positions, generated_positions;
  std::vector<Eigen::MatrixXd> real_features, generated_features;
  for (const auto& w : data.test) {
    real_positions.push_back(positions_from_features(data.frames_of(w), data.window, start_frame()));
    real_features.push_back(standardized_features(model, real_positions.back(), data.window));
  }
  e.generated_windows = options.samples > 0 ? options.samples : e.test_windows;
  const Eigen::MatrixXd generated = generate_features(model, e.generated_windows, data.window, options.seed);
  for (int i = 0; i < e.generated_windows; ++i) {
    const Eigen::RowVectorXd row = generated.row(i);
    std::vector<Vec3> p = positions_from_features(row.data(), data.window, start_frame());
    smooth_positions(p, data.window, options.smooth_hz);
    PoseFit fit = fit_pose(model, p, data.window);
    e.fit_error_mean += fit.mean_error / e.generated_windows;
    std::vector<Vec3> fitted = world_positions(fit.clip);
    generated_features.push_back(standardized_features(model, fitted, data.window));
    generated_positions.push_back(std::move(fitted));
  }
  e.real = motion_statistics(real_positions, real_features, data.window);
  e.generated = motion_statistics(generated_positions, generated_features, data.window);
  e.frechet = frechet_distance(generated_features, real_features);
  return e;
}

nlohmann::json Evaluation::to_json() const {
  auto stats = [](const MotionStatistics& s) {
    return nlohmann::json{{"jerk", s.jerk}, {"high_frequency_share", s.high_frequency_share}, {"foot_skating", s.foot_skating}, {"diversity", s.diversity}};
  };
  return {{"test_windows", test_windows},
          {"generated_windows", generated_windows},
          {"window", window},
          {"smooth_hz", smooth_hz},
          {"reconstruction_per_frame", reconstruction_per_frame},
          {"kl_per_frame", kl_per_frame},
          {"negative_elbo", negative_elbo},
          {"real", stats(real)},
          {"generated", stats(generated)},
          {"jerk_ratio", jerk_ratio()},
          {"high_frequency_ratio", high_frequency_ratio()},
          {"diversity_ratio", diversity_ratio()},
          {"frechet", frechet},
          {"pose_fit_error_m", fit_error_mean}};
}

namespace {
std::string hz_text(double hz) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", hz);
  return text;
}
}  // namespace

std::string Evaluation::to_table() const {
  char text[1200];
  std::snprintf(text, sizeof text,
                "test windows %d, generated windows %d, %d frames each, smoothing %s\n"
                "reconstruction per frame   %.4f\n"
                "KL per frame               %.4f\n"
                "negative ELBO per window   %.2f\n"
                "                           generated     real    ratio\n"
                "jerk (m/s^3)               %9.2f %8.2f %8.3f\n"
                "energy share >= 5 Hz       %9.4f %8.4f %8.3f\n"
                "foot skating share         %9.4f %8.4f\n"
                "diversity                  %9.3f %8.3f %8.3f\n"
                "Frechet distance           %.3f\n"
                "pose fit error (mean)      %.1f mm",
                test_windows, generated_windows, window, smooth_hz > 0 ? (hz_text(smooth_hz) + " Hz").c_str() : "off", reconstruction_per_frame,
                kl_per_frame, negative_elbo, generated.jerk, real.jerk, jerk_ratio(), generated.high_frequency_share, real.high_frequency_share,
                high_frequency_ratio(), generated.foot_skating, real.foot_skating, generated.diversity, real.diversity, diversity_ratio(), frechet,
                fit_error_mean * 1000);
  return text;
}

}  // namespace mtk::vrnn
