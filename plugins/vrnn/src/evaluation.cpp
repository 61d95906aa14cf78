#include "evaluation.hpp"

#include "generate.hpp"
#include "training.hpp"

#include <mtk/fk.hpp>
#include <mtk/options.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>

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
        signal[static_cast<std::size_t>(t)] =
            p[static_cast<std::size_t>(t) * rig_joints + static_cast<std::size_t>(j)][k] - p[static_cast<std::size_t>(t) * rig_joints][k];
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

// Foot-frames skating (near the floor y = 0 and moving), and frames floating / below.
struct Ground {
  int skate = 0, feet = 0, floating = 0, below = 0, frames = 0;
};
Ground grounding(const std::vector<Vec3>& p, int frames) {
  Ground g;
  for (int t = 0; t < frames; ++t) {
    double low = std::numeric_limits<double>::infinity();
    for (int j : foot_joints) {
      const Vec3& a = p[static_cast<std::size_t>(t) * rig_joints + static_cast<std::size_t>(j)];
      low = std::min(low, a.y());
      if (t == 0) continue;
      const Vec3& b = p[static_cast<std::size_t>(t - 1) * rig_joints + static_cast<std::size_t>(j)];
      const double speed = std::hypot(a.x() - b.x(), a.z() - b.z()) * feature_fps;
      ++g.feet;
      if (a.y() < 0.05 && speed > 0.5) ++g.skate;
    }
    ++g.frames;
    if (low > 0.05) ++g.floating;
    if (low < -0.02) ++g.below;
  }
  return g;
}

double mean_speed(const std::vector<Vec3>& p, int frames) {
  double sum = 0;
  int n = 0;
  for (int t = 1; t < frames; ++t)
    for (int j = 0; j < rig_joints; ++j, ++n)
      sum += (p[static_cast<std::size_t>(t) * rig_joints + static_cast<std::size_t>(j)] -
              p[static_cast<std::size_t>(t - 1) * rig_joints + static_cast<std::size_t>(j)])
                 .norm();
  return n ? sum / n * feature_fps : 0;
}

// The paper's features of world positions, standardized by `mean` and `stdev`.
Eigen::MatrixXd paper_features(const std::vector<Vec3>& positions, int frames, const Eigen::RowVectorXd& mean,
                               const Eigen::RowVectorXd& stdev) {
  RigMotion rig;
  rig.positions = positions;
  const std::vector<double> f = compute_features(rig);
  Eigen::MatrixXd out =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(f.data(), frames, feature_dims);
  out.rowwise() -= mean;
  out.array().rowwise() /= stdev.array();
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
    Eigen::MatrixXd all(rows, windows.front().cols());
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

MotionStatistics motion_statistics(const std::vector<std::vector<Vec3>>& positions, const std::vector<Eigen::MatrixXd>& features,
                                   int frames) {
  MotionStatistics s;
  double high = 0, total = 0;
  Ground g;
  for (const auto& p : positions) {
    s.jerk += jerk(p, frames) / static_cast<double>(positions.size());
    s.speed += mean_speed(p, frames) / static_cast<double>(positions.size());
    auto [h, t] = spectrum(p, frames);
    high += h, total += t;
    const Ground w = grounding(p, frames);
    g.skate += w.skate, g.feet += w.feet, g.floating += w.floating, g.below += w.below, g.frames += w.frames;
  }
  s.high_frequency_share = total > 0 ? high / total : 0;
  s.foot_skating = g.feet ? static_cast<double>(g.skate) / g.feet : 0;
  s.floating = g.frames ? static_cast<double>(g.floating) / g.frames : 0;
  s.penetration = g.frames ? static_cast<double>(g.below) / g.frames : 0;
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

namespace {

// A real window's positions with the clip's floor (its lowest joint at its first frame) at y = 0.
std::vector<Vec3> real_window(const Dataset& data, const Dataset::Window& w) {
  const auto& c = data.clips[static_cast<std::size_t>(w.clip)];
  const double floor = floor_height(c.positions.data());
  std::vector<Vec3> out(c.positions.begin() + static_cast<std::ptrdiff_t>(w.first) * rig_joints,
                        c.positions.begin() + static_cast<std::ptrdiff_t>(w.first + data.window) * rig_joints);
  for (Vec3& p : out) p.y() -= floor;
  return out;
}

}  // namespace

Evaluation evaluate(const Model& model, Dataset& data, const EvaluationOptions& options) {
  if (model.kind == FeatureKind::rotations && data.kind != FeatureKind::rotations) use_rotation_features(data, model.rest_offsets);
  Evaluation e;
  e.window = data.window;
  e.test_windows = static_cast<int>(data.test.size());
  e.train_windows = static_cast<int>(data.train.size());
  e.test_clips = static_cast<int>(data.sources(data.test).size());
  e.smooth_hz = options.smooth_hz;
  e.ground = options.ground;
  e.temperature = options.temperature;
  const int frames = data.window;
  const Matrix<float> test = window_matrix(data, data.test, model);
  const LossSummary loss = evaluate_loss(model, test, frames, options.threads);
  e.reconstruction_per_frame = loss.reconstruction / frames;
  e.kl_per_frame = loss.kl / frames;
  e.negative_elbo = loss.reconstruction + loss.kl;

  // The feature space of the comparisons: the paper's features, standardized on training clips.
  std::vector<std::vector<Vec3>> train_positions, real_positions, generated_positions, long_positions;
  for (const auto& w : data.train) train_positions.push_back(real_window(data, w));
  for (const auto& w : data.test) real_positions.push_back(real_window(data, w));
  const Eigen::RowVectorXd zero = Eigen::RowVectorXd::Zero(feature_dims), one = Eigen::RowVectorXd::Ones(feature_dims);
  std::vector<Eigen::MatrixXd> train_features;
  Eigen::RowVectorXd sum = zero, sum2 = zero;
  for (const auto& p : train_positions) {
    train_features.push_back(paper_features(p, frames, zero, one));
    sum += train_features.back().colwise().sum(), sum2 += train_features.back().array().square().matrix().colwise().sum();
  }
  const double n = static_cast<double>(frames) * static_cast<double>(train_positions.size());
  const Eigen::RowVectorXd mean = sum / n;
  Eigen::RowVectorXd stdev = (sum2 / n - mean.array().square().matrix()).cwiseMax(0.0).cwiseSqrt();
  for (Eigen::Index k = 0; k < stdev.size(); ++k)
    if (!(stdev(k) > 1e-8)) stdev(k) = 1;
  for (Eigen::MatrixXd& f : train_features) {  // standardized in place: computed once
    f.rowwise() -= mean;
    f.array().rowwise() /= stdev.array();
  }
  auto features_of = [&](const std::vector<std::vector<Vec3>>& windows, int length) {
    std::vector<Eigen::MatrixXd> out;
    for (const auto& p : windows) out.push_back(paper_features(p, length, mean, stdev));
    return out;
  };
  const std::vector<Eigen::MatrixXd> real_features = features_of(real_positions, frames);

  const DecodeOptions decode{options.smooth_hz, options.ground};
  // 1024 windows at least: the Frechet ratio of one model moved between 1.4 and 2.3 from
  // seed to seed with 64 windows, 1.41-1.66 with 256, 1.52-1.58 with 1024.
  e.generated_windows = options.samples > 0 ? options.samples : std::max(1024, e.test_windows);
  const Eigen::MatrixXd generated =
      generate_features(model, e.generated_windows, frames, options.seed, {}, 0, options.temperature, options.threads);
  const std::vector<Decoded> decoded = decode_sequences(model, generated, frames, start_frame(), decode, options.threads);
  std::set<int> starts;
  for (int i = 0; i < e.generated_windows; ++i) {
    starts.insert(start_of(model, options.seed, i));
    const Decoded& d = decoded[static_cast<std::size_t>(i)];
    e.fit_error_mean += d.fit_mean / e.generated_windows;
    e.fit_error_max = std::max(e.fit_error_max, d.fit_max);
    e.bone_error_mean += d.bone_mean / e.generated_windows;
    e.bone_error_max = std::max(e.bone_error_max, d.bone_max);
    generated_positions.push_back(world_positions(d.clip));
  }
  e.distinct_starts = model.start_count() > 0 ? static_cast<int>(starts.size()) : 0;
  const std::vector<Eigen::MatrixXd> generated_features = features_of(generated_positions, frames);
  e.real = motion_statistics(real_positions, real_features, frames);
  e.generated = motion_statistics(generated_positions, generated_features, frames);
  e.frechet = frechet_distance(generated_features, real_features);
  e.frechet_baseline = frechet_distance(real_features, train_features);

  if (options.long_frames > frames && options.long_samples > 0) {
    e.long_frames = options.long_frames;
    e.long_samples = options.long_samples;
    const Eigen::MatrixXd long_rows =
        generate_features(model, options.long_samples, options.long_frames, options.seed + 1, {}, 0, options.temperature, options.threads);
    const std::vector<Decoded> long_decoded =
        decode_sequences(model, long_rows, options.long_frames, start_frame(), decode, options.threads);
    for (const Decoded& d : long_decoded) {
      std::vector<Vec3> all = world_positions(d.clip);
      long_positions.emplace_back(all.end() - static_cast<std::ptrdiff_t>(frames) * rig_joints, all.end());
    }
    const std::vector<Eigen::MatrixXd> long_features = features_of(long_positions, frames);
    e.long_horizon = motion_statistics(long_positions, long_features, frames);
    e.frechet_long = frechet_distance(long_features, real_features);
  }
  return e;
}

nlohmann::json MotionStatistics::to_json() const {
  return {{"jerk", jerk},
          {"high_frequency_share", high_frequency_share},
          {"foot_skating", foot_skating},
          {"diversity", diversity},
          {"floating", floating},
          {"penetration", penetration},
          {"speed", speed}};
}

nlohmann::json Evaluation::to_json() const {
  auto ratios = [&](const MotionStatistics& g) {
    return nlohmann::json{{"jerk", g.jerk / real.jerk},
                          {"high_frequency", g.high_frequency_share / real.high_frequency_share},
                          {"diversity", g.diversity / real.diversity},
                          {"speed", g.speed / real.speed}};
  };
  nlohmann::json j = {{"test_windows", test_windows},
                      {"test_clips", test_clips},
                      {"train_windows", train_windows},
                      {"generated_windows", generated_windows},
                      {"window", window},
                      {"smooth_hz", smooth_hz},
                      {"ground", ground},
                      {"temperature", temperature},
                      {"reconstruction_per_frame", reconstruction_per_frame},
                      {"kl_per_frame", kl_per_frame},
                      {"negative_elbo", negative_elbo},
                      {"real", real.to_json()},
                      {"generated", generated.to_json()},
                      {"ratios", ratios(generated)},
                      {"frechet", frechet},
                      {"frechet_baseline", frechet_baseline},
                      {"frechet_ratio", frechet_ratio()},
                      {"bone_length_error", {{"mean", bone_error_mean}, {"max", bone_error_max}}},
                      {"pose_fit_error_m", {{"mean", fit_error_mean}, {"max", fit_error_max}}},
                      {"distinct_starts", distinct_starts}};
  if (long_frames > 0) {
    j["long_horizon"] = {{"frames", long_frames},
                         {"samples", long_samples},
                         {"last_window", long_horizon.to_json()},
                         {"ratios", ratios(long_horizon)},
                         {"frechet", frechet_long},
                         {"frechet_ratio", frechet_baseline > 0 ? frechet_long / frechet_baseline : 0}};
  }
  return j;
}

std::string Evaluation::to_table() const {
  std::string out;
  char line[256];
  auto add = [&](const char* format, auto... values) {
    std::snprintf(line, sizeof line, format, values...);
    out += line;
  };
  add("held-out clips %d (%d windows), training windows %d, generated windows %d, %d frames each\n", test_clips, test_windows,
      train_windows, generated_windows, window);
  add("smoothing %s, grounding %s, temperature %g, distinct starts %d\n", smooth_hz > 0 ? (number_text(smooth_hz) + " Hz").c_str() : "off",
      ground ? "on" : "off", temperature, distinct_starts);
  add("reconstruction per frame   %.4f\nKL per frame               %.4f\nnegative ELBO per window   %.2f\n", reconstruction_per_frame,
      kl_per_frame, negative_elbo);
  const bool has_long = long_frames > 0;
  add("                           generated     real    ratio%s\n", has_long ? "   last 128 of long   ratio" : "");
  auto row = [&](const char* name, double g, double r, double l, bool ratio) {
    if (ratio)
      add("%-26s %9.4f %8.4f %8.3f", name, g, r, r != 0 ? g / r : 0);
    else
      add("%-26s %9.4f %8.4f %8s", name, g, r, "");
    if (has_long) {
      if (ratio)
        add(" %18.4f %7.3f", l, r != 0 ? l / r : 0);
      else
        add(" %18.4f", l);
    }
    out += "\n";
  };
  row("jerk (m/s^3)", generated.jerk, real.jerk, long_horizon.jerk, true);
  row("energy share >= 5 Hz", generated.high_frequency_share, real.high_frequency_share, long_horizon.high_frequency_share, true);
  row("diversity", generated.diversity, real.diversity, long_horizon.diversity, true);
  row("mean joint speed (m/s)", generated.speed, real.speed, long_horizon.speed, true);
  row("foot skating share", generated.foot_skating, real.foot_skating, long_horizon.foot_skating, false);
  row("floating share (> 5 cm)", generated.floating, real.floating, long_horizon.floating, false);
  row("penetration share (< -2 cm)", generated.penetration, real.penetration, long_horizon.penetration, false);
  add("Frechet distance           %.3f (held-out real vs training real: %.3f; ratio %.2f)", frechet, frechet_baseline, frechet_ratio());
  if (has_long) add("; last 128 of long: %.3f (ratio %.2f)", frechet_long, frechet_baseline > 0 ? frechet_long / frechet_baseline : 0);
  out += "\n";
  add("bone-length error          mean %.2f %%, max %.2f %% (the model's own output, before any fit)\n", bone_error_mean * 100,
      bone_error_max * 100);
  add("pose fit error             mean %.1f mm, max %.1f mm", fit_error_mean * 1000, fit_error_max * 1000);
  return out;
}

}  // namespace mtk::vrnn
