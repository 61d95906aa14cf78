#include "evaluation.hpp"

#include "generate.hpp"
#include "training.hpp"

#include <mtk/fk.hpp>
#include <mtk/io.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/options.hpp>
#include <mtk/plugin/registry.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>

namespace mtk::vrnn {

namespace {

using Window = std::vector<Vec3>;  // frames x 19

const Vec3& at(const Window& p, int frame, int joint) {
  return p[static_cast<std::size_t>(frame) * rig_joints + static_cast<std::size_t>(joint)];
}

constexpr std::array<int, 8> leg_joints = {left_up_leg, left_leg, left_foot, left_toe, right_up_leg, right_leg, right_foot, right_toe};
constexpr std::array<int, 5> spine_head_joints = {hips, spine, spine1, neck1, head};
constexpr std::array<int, 6> arm_joints = {left_arm, left_fore_arm, left_hand, right_arm, right_fore_arm, right_hand};

// Mean |d^3 p / dt^3| over frames and the given joints, of p relative to the hips or not.
template <typename Joints>
double jerk(const Window& p, int frames, const Joints& joints, bool root_relative = false) {
  double sum = 0;
  int n = 0;
  const double fps3 = feature_fps * feature_fps * feature_fps;
  for (int t = 3; t < frames; ++t)
    for (int j : joints) {
      auto q = [&](int f) { return root_relative ? Vec3(at(p, f, j) - at(p, f, hips)) : at(p, f, j); };
      sum += ((q(t) - 3 * q(t - 1) + 3 * q(t - 2) - q(t - 3)) * fps3).norm();
      ++n;
    }
  return n ? sum / n : 0;
}

std::array<int, rig_joints> all_joints() {
  std::array<int, rig_joints> out{};
  for (int j = 0; j < rig_joints; ++j) out[static_cast<std::size_t>(j)] = j;
  return out;
}

// Energy at >= 5 Hz and in all (DC excluded) of root-relative coordinates.
std::pair<double, double> spectrum(const Window& p, int frames) {
  double high = 0, total = 0;
  std::vector<double> signal(static_cast<std::size_t>(frames));
  for (int j = 1; j < rig_joints; ++j)
    for (int k = 0; k < 3; ++k) {
      double mean = 0;
      for (int t = 0; t < frames; ++t) {
        signal[static_cast<std::size_t>(t)] = at(p, t, j)[k] - at(p, t, hips)[k];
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

// Foot-joint-frames skating, frames floating and below, against the clip's floor.
struct Ground {
  long skate = 0, feet = 0, floating = 0, below = 0, frames = 0;
};
Ground grounding(const MeasuredWindow& w, int frames) {
  Ground g;
  const double floor = w.floor;
  for (int t = 0; t < frames; ++t) {
    double low = std::numeric_limits<double>::infinity();
    for (int j : foot_joints) {
      const Vec3& a = at(w.positions, t, j);
      low = std::min(low, a.y());
      if (t == 0) continue;
      const Vec3& b = at(w.positions, t - 1, j);
      const double speed = std::hypot(a.x() - b.x(), a.z() - b.z()) * feature_fps;
      ++g.feet;
      if (a.y() - floor < 0.05 && b.y() - floor < 0.05 && speed > 0.5) ++g.skate;
    }
    ++g.frames;
    if (low - floor > 0.05) ++g.floating;
    if (low - floor < -0.02) ++g.below;
  }
  return g;
}

double mean_speed(const Window& p, int frames) {
  double sum = 0;
  int n = 0;
  for (int t = 1; t < frames; ++t)
    for (int j = 0; j < rig_joints; ++j, ++n) sum += (at(p, t, j) - at(p, t - 1, j)).norm();
  return n ? sum / n * feature_fps : 0;
}

// The paper's features of a window's positions, standardized by `mean` and `stdev`.
Eigen::MatrixXd paper_features(const Window& positions, int frames, const Eigen::RowVectorXd& mean, const Eigen::RowVectorXd& stdev) {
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

// The q-th quantile of `v`, linearly interpolated between order statistics (NumPy's default).
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double at = q * static_cast<double>(v.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(at)), high = std::min(low + 1, v.size() - 1);
  return v[low] + (v[high] - v[low]) * (at - static_cast<double>(low));
}

double clip_floor(std::span<const Vec3> positions) {
  std::vector<double> heights;
  const std::size_t frames = positions.size() / rig_joints;
  for (std::size_t t = 0; t < frames; ++t)
    for (int j : foot_joints) heights.push_back(positions[t * rig_joints + static_cast<std::size_t>(j)].y());
  return quantile(std::move(heights), 0.05);
}

std::vector<MeasuredWindow> measured_windows(const std::vector<Vec3>& positions, int frames, bool last_only) {
  std::vector<MeasuredWindow> out;
  const int total = static_cast<int>(positions.size() / rig_joints);
  if (total < frames || frames <= 0) return out;
  const double floor = clip_floor(positions);
  auto take = [&](int first) {
    out.push_back({Window(positions.begin() + static_cast<std::ptrdiff_t>(first) * rig_joints,
                          positions.begin() + static_cast<std::ptrdiff_t>(first + frames) * rig_joints),
                   floor});
  };
  if (last_only)
    take(total - frames);
  else
    for (int first = 0; first + frames <= total; first += frames) take(first);
  return out;
}

MotionStatistics motion_statistics(const std::vector<MeasuredWindow>& windows, const std::vector<Eigen::MatrixXd>& features, int frames) {
  MotionStatistics s;
  s.windows = static_cast<int>(windows.size());
  if (windows.empty()) return s;
  const double n = static_cast<double>(windows.size());
  double high = 0, total = 0;
  Ground g;
  for (const MeasuredWindow& w : windows) {
    const Window& p = w.positions;
    s.jerk += jerk(p, frames, all_joints()) / n;
    s.jerk_legs += jerk(p, frames, leg_joints) / n;
    s.jerk_spine_head += jerk(p, frames, spine_head_joints) / n;
    s.jerk_arms += jerk(p, frames, arm_joints) / n;
    const double speed = mean_speed(p, frames);
    s.speed += speed / n;
    s.jerk_per_speed.push_back(speed > 0 ? jerk(p, frames, all_joints(), true) / speed : 0);
    auto [h, t] = spectrum(p, frames);
    high += h, total += t;
    const Ground wg = grounding(w, frames);
    g.skate += wg.skate, g.feet += wg.feet, g.floating += wg.floating, g.below += wg.below, g.frames += wg.frames;
  }
  s.jerk_per_speed_median = quantile(s.jerk_per_speed, 0.5);
  s.jerk_per_speed_p25 = quantile(s.jerk_per_speed, 0.25);
  s.jerk_per_speed_p75 = quantile(s.jerk_per_speed, 0.75);
  s.high_frequency_share = total > 0 ? high / total : 0;
  s.foot_skating = g.feet ? static_cast<double>(g.skate) / static_cast<double>(g.feet) : 0;
  s.floating = g.frames ? static_cast<double>(g.floating) / static_cast<double>(g.frames) : 0;
  s.penetration = g.frames ? static_cast<double>(g.below) / static_cast<double>(g.frames) : 0;
  double distance = 0;
  int pairs = 0;
  // Pairs (i, i + n/2) cover every window once and stay cheap for large n.
  const std::size_t count = features.size(), half = std::max<std::size_t>(1, count / 2);
  for (std::size_t i = 0; i + half < count; ++i) {
    distance += (features[i] - features[i + half]).rowwise().norm().mean();
    ++pairs;
  }
  s.diversity = pairs ? distance / pairs : 0;
  return s;
}

Clip through_bvh_clip(const Registry& registry, const Clip& clip, const std::filesystem::path& save, const std::string& name,
                      Diagnostics& diagnostics) {
  const std::filesystem::path file = save.empty() ? std::filesystem::path(name) : save / name;
  MemoryOutputSink sink(file);
  registry.write(registry.exporter_for(file, "bvh"), clip, sink, {}, diagnostics);
  const std::string bytes = sink.text();
  if (!save.empty()) {
    FileOutputSink out(file);
    out.stream() << bytes;
    out.commit();
  }
  const InputSource source = InputSource::from_memory(bytes, file.string());
  return to_up_axis(to_metres(registry.read(registry.importer_for(source, "bvh"), source, {}, diagnostics)), UpAxis::y);
}

namespace {

// What a user gets from a clip written as BVH, read back: its rig joints' world positions.
std::vector<Vec3> through_bvh(const Registry& registry, const Clip& clip, const std::filesystem::path& save, const std::string& name,
                              Diagnostics& diagnostics) {
  const std::filesystem::path file = save.empty() ? std::filesystem::path(name) : save / name;
  return rig_positions(through_bvh_clip(registry, clip, save, name, diagnostics), file.string()).positions;
}

std::string numbered(const char* stem, std::size_t i) {
  char text[64];
  std::snprintf(text, sizeof text, "%s_%04zu.bvh", stem, i);
  return text;
}

}  // namespace

Evaluation evaluate(const Model& model, Dataset& data, const EvaluationOptions& options) {
  if (!options.registry || !options.synthesizer) throw Error(ErrorCode::internal, "the evaluation needs the registry and the synthesizer");
  const Registry& registry = *options.registry;
  if (model.kind == FeatureKind::rotations && (data.kind != FeatureKind::rotations || data.contacts != model.contacts))
    use_rotation_features(data, model.rest_offsets, model.contacts);
  Evaluation e;
  e.window = data.window;
  e.test_windows = static_cast<int>(data.test.size());
  e.train_windows = static_cast<int>(data.train.size());
  e.smooth_hz = options.smooth_hz;
  e.ground = options.ground;
  e.temperature = options.temperature;
  const int frames = data.window;
  const Matrix<float> test = window_matrix(data, data.test, model);
  const LossSummary loss = evaluate_loss(model, test, frames, options.threads);
  e.reconstruction_per_frame = loss.reconstruction / frames;
  e.kl_per_frame = loss.kl / frames;
  e.negative_elbo = loss.reconstruction + loss.kl;

  WarningsOnly quiet;
  quiet.to = options.diagnostics;
  // Real clips: every held-out and every training file as converted to the rig, through BVH,
  // in whole windows (mirror images are not files anyone has).
  std::set<int> test_clips, train_clips;
  for (const auto& w : data.test) test_clips.insert(w.clip);
  for (const auto& w : data.train) train_clips.insert(w.clip);
  auto real_windows = [&](const std::set<int>& clips, const char* folder) {
    std::vector<MeasuredWindow> out;
    int files = 0;
    for (int c : clips) {
      const auto& clip = data.clips[static_cast<std::size_t>(c)];
      if (clip.mirrored) continue;
      if (!clip.clip) throw Error(ErrorCode::internal, "the evaluation needs the data's clips");
      // Numbered in clip order, so that a sorted listing gives the windows in this order.
      char number[16];
      std::snprintf(number, sizeof number, "%04d_", c);
      const std::string name = number + std::filesystem::path(clip.source).stem().string() + ".bvh";
      const std::vector<Vec3> p =
          through_bvh(registry, *clip.clip, options.save.empty() ? options.save : options.save / folder, name, quiet);
      for (MeasuredWindow& w : measured_windows(p, frames)) out.push_back(std::move(w));
      ++files;
    }
    return std::pair{std::move(out), files};
  };
  if (!options.save.empty())
    for (const char* folder : {"generated", "long", "real", "train"}) std::filesystem::create_directories(options.save / folder);
  auto [real_positions, real_files] = real_windows(test_clips, "real");
  auto [train_positions, train_files] = real_windows(train_clips, "train");
  e.test_clips = real_files;
  e.train_clips = train_files;
  e.train_real_windows = static_cast<int>(train_positions.size());
  if (real_positions.empty() || train_positions.empty())
    throw Error(ErrorCode::bad_input, "the held-out or the training clips hold no window of " + std::to_string(frames) + " frames");

  // The feature space of the comparisons: the paper's features, standardized on training windows.
  const Eigen::RowVectorXd zero = Eigen::RowVectorXd::Zero(feature_dims), one = Eigen::RowVectorXd::Ones(feature_dims);
  std::vector<Eigen::MatrixXd> train_features;
  Eigen::RowVectorXd sum = zero, sum2 = zero;
  for (const auto& w : train_positions) {
    train_features.push_back(paper_features(w.positions, frames, zero, one));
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
  auto features_of = [&](const std::vector<MeasuredWindow>& windows) {
    std::vector<Eigen::MatrixXd> out;
    for (const auto& w : windows) out.push_back(paper_features(w.positions, frames, mean, stdev));
    return out;
  };
  const std::vector<Eigen::MatrixXd> real_features = features_of(real_positions);

  // Generated clips as `mtk synth vrnn --frames 128 --count N --seed S` makes and writes them.
  // 1024 at least: the Frechet ratio of one model moved between 1.4 and 2.3 from seed to
  // seed with 64 windows, 1.41-1.66 with 256, 1.52-1.58 with 1024.
  e.generated_windows = options.samples > 0 ? options.samples : std::max(1024, e.test_windows);
  std::vector<MeasuredWindow> generated_positions, long_positions;
  std::set<std::string> starts;
  registry.synthesize_each(
      *options.synthesizer, frames, e.generated_windows, options.seed, options.synthesis_options, quiet, nullptr, [&](Clip&& clip, int i) {
        for (const auto& [key, value] : clip.metadata.properties)
          if (key == "vrnn start") starts.insert(value);
        const std::vector<Vec3> p = through_bvh(registry, clip, options.save.empty() ? options.save : options.save / "generated",
                                                numbered("g", static_cast<std::size_t>(i)), quiet);
        for (MeasuredWindow& w : measured_windows(p, frames, true)) generated_positions.push_back(std::move(w));
      });
  e.distinct_starts = static_cast<int>(starts.size());
  const std::vector<Eigen::MatrixXd> generated_features = features_of(generated_positions);
  e.real = motion_statistics(real_positions, real_features, frames);
  e.training = motion_statistics(train_positions, train_features, frames);
  e.generated = motion_statistics(generated_positions, generated_features, frames);
  e.frechet = frechet_distance(generated_features, real_features);
  e.frechet_baseline = frechet_distance(real_features, train_features);

  // Bone lengths. A rotation model poses the rig by forward kinematics, so its own output
  // keeps them by construction: what can go wrong is the file, so they are measured on the
  // windows read back. A position model's own output, before the pose fit, has its own
  // lengths, and the fit its error: those need the model's output again.
  if (model.kind == FeatureKind::rotations) {
    e.bones_from_files = true;
    std::size_t windows = 0;
    for (const MeasuredWindow& w : generated_positions) {
      const auto [mean, max] = bone_length_error(model.rest_offsets, w.positions);
      e.bone_error_mean += mean, e.bone_error_max = std::max(e.bone_error_max, max), ++windows;
    }
    if (windows) e.bone_error_mean /= static_cast<double>(windows);
  } else {
    const DecodeOptions decode{.smooth_hz = options.smooth_hz, .ground = options.ground};
    const Eigen::MatrixXd generated =
        generate_features(model, e.generated_windows, frames, options.seed, {}, 0, options.temperature, options.threads);
    const std::vector<Decoded> decoded = decode_sequences(model, generated, frames, start_frame(), decode, options.threads);
    for (const Decoded& d : decoded) {
      e.fit_error_mean += d.fit_mean / e.generated_windows;
      e.fit_error_max = std::max(e.fit_error_max, d.fit_max);
      e.bone_error_mean += d.bone_mean / e.generated_windows;
      e.bone_error_max = std::max(e.bone_error_max, d.bone_max);
    }
  }

  if (options.long_frames > frames && options.long_samples > 0) {
    e.long_frames = options.long_frames;
    e.long_samples = options.long_samples;
    registry.synthesize_each(*options.synthesizer, options.long_frames, options.long_samples, options.seed + 1, options.synthesis_options,
                             quiet, nullptr, [&](Clip&& clip, int i) {
                               const std::vector<Vec3> p =
                                   through_bvh(registry, clip, options.save.empty() ? options.save : options.save / "long",
                                               numbered("l", static_cast<std::size_t>(i)), quiet);
                               for (MeasuredWindow& w : measured_windows(p, frames, true)) long_positions.push_back(std::move(w));
                             });
    const std::vector<Eigen::MatrixXd> long_features = features_of(long_positions);
    e.long_horizon = motion_statistics(long_positions, long_features, frames);
    e.frechet_long = frechet_distance(long_features, real_features);
  }
  return e;
}

nlohmann::json MotionStatistics::to_json() const {
  return {{"windows", windows},
          {"jerk", jerk},
          {"jerk_legs", jerk_legs},
          {"jerk_spine_head", jerk_spine_head},
          {"jerk_arms", jerk_arms},
          {"speed", speed},
          {"jerk_per_speed", {{"median", jerk_per_speed_median}, {"p25", jerk_per_speed_p25}, {"p75", jerk_per_speed_p75}}},
          {"high_frequency_share", high_frequency_share},
          {"foot_skating", foot_skating},
          {"floating", floating},
          {"penetration", penetration},
          {"diversity", diversity}};
}

namespace {

// Generated against real: the ratios the targets are stated in.
nlohmann::json ratios(const MotionStatistics& g, const MotionStatistics& real) {
  auto ratio = [](double a, double b) { return b != 0 ? a / b : 0.0; };
  const double real_p75 = real.jerk_per_speed_p75;
  const double above =
      g.jerk_per_speed.empty()
          ? 0.0
          : static_cast<double>(std::count_if(g.jerk_per_speed.begin(), g.jerk_per_speed.end(), [&](double v) { return v > real_p75; })) /
                static_cast<double>(g.jerk_per_speed.size());
  return {{"jerk", ratio(g.jerk, real.jerk)},
          {"jerk_legs", ratio(g.jerk_legs, real.jerk_legs)},
          {"jerk_spine_head", ratio(g.jerk_spine_head, real.jerk_spine_head)},
          {"jerk_arms", ratio(g.jerk_arms, real.jerk_arms)},
          {"speed", ratio(g.speed, real.speed)},
          {"jerk_per_speed", ratio(g.jerk_per_speed_median, real.jerk_per_speed_median)},
          {"jerk_per_speed_above_real_p75", above},
          {"high_frequency", ratio(g.high_frequency_share, real.high_frequency_share)},
          {"diversity", ratio(g.diversity, real.diversity)}};
}

}  // namespace

nlohmann::json Evaluation::to_json() const {
  nlohmann::json j = {
      {"test_windows", test_windows},
      {"test_clips", test_clips},
      {"train_windows", train_windows},
      {"train_clips", train_clips},
      {"train_real_windows", train_real_windows},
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
      {"training", training.to_json()},
      {"ratios", ratios(generated, real)},
      {"ratios_to_training", ratios(generated, training)},
      {"frechet", frechet},
      {"frechet_baseline", frechet_baseline},
      {"frechet_ratio", frechet_ratio()},
      {"bone_length_error", {{"mean", bone_error_mean}, {"max", bone_error_max}, {"of", bones_from_files ? "files" : "model output"}}},
      {"pose_fit_error_m", {{"mean", fit_error_mean}, {"max", fit_error_max}}},
      {"distinct_starts", distinct_starts}};
  if (long_frames > 0) {
    j["long_horizon"] = {{"frames", long_frames},
                         {"samples", long_samples},
                         {"last_window", long_horizon.to_json()},
                         {"ratios", ratios(long_horizon, real)},
                         {"ratios_to_training", ratios(long_horizon, training)},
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
  add("measured on BVH files read back: %d generated clips of %d frames; %d held-out clips (%d windows); %d training clips (%d "
      "windows) for the Frechet baseline\n",
      generated_windows, window, test_clips, real.windows, train_clips, train_real_windows);
  add("smoothing %s, grounding %s, temperature %g, distinct starts %d\n", smooth_hz > 0 ? (number_text(smooth_hz) + " Hz").c_str() : "off",
      ground ? "on" : "off", temperature, distinct_starts);
  add("reconstruction per frame   %.4f\nKL per frame               %.4f\nnegative ELBO per window   %.2f\n", reconstruction_per_frame,
      kl_per_frame, negative_elbo);
  const bool has_long = long_frames > 0;
  const nlohmann::json r = ratios(generated, real), rt = ratios(generated, training), lr = ratios(long_horizon, real);
  add("                              generated  held-out   ratio  training   ratio%s\n", has_long ? "  last 128 of long   ratio" : "");
  auto row = [&](const char* name, double g, double held, double train, double l, const char* key) {
    if (key)
      add("%-29s %9.4f %9.4f %7.3f %9.4f %7.3f", name, g, held, r.at(key).get<double>(), train, rt.at(key).get<double>());
    else
      add("%-29s %9.4f %9.4f %7s %9.4f %7s", name, g, held, "", train, "");
    if (has_long) {
      if (key)
        add(" %17.4f %7.3f", l, lr.at(key).get<double>());
      else
        add(" %17.4f", l);
    }
    out += "\n";
  };
  const MotionStatistics& g = generated;
  const MotionStatistics& t = training;
  const MotionStatistics& l = long_horizon;
  row("jerk, all joints (m/s^3)", g.jerk, real.jerk, t.jerk, l.jerk, "jerk");
  row("  legs", g.jerk_legs, real.jerk_legs, t.jerk_legs, l.jerk_legs, "jerk_legs");
  row("  spine and head", g.jerk_spine_head, real.jerk_spine_head, t.jerk_spine_head, l.jerk_spine_head, "jerk_spine_head");
  row("  arms and hands", g.jerk_arms, real.jerk_arms, t.jerk_arms, l.jerk_arms, "jerk_arms");
  row("mean joint speed (m/s)", g.speed, real.speed, t.speed, l.speed, "speed");
  row("jerk per speed, median (1/s^2)", g.jerk_per_speed_median, real.jerk_per_speed_median, t.jerk_per_speed_median,
      l.jerk_per_speed_median, "jerk_per_speed");
  // The share of generated windows above the reference's 75th percentile, in the ratio columns.
  add("%-29s %9s %9s %7.3f %9s %7.3f", "  share above its 75th pct.", "", "", r.at("jerk_per_speed_above_real_p75").get<double>(), "",
      rt.at("jerk_per_speed_above_real_p75").get<double>());
  if (has_long) add(" %17s %7.3f", "", lr.at("jerk_per_speed_above_real_p75").get<double>());
  out += "\n";
  row("energy share >= 5 Hz", g.high_frequency_share, real.high_frequency_share, t.high_frequency_share, l.high_frequency_share,
      "high_frequency");
  row("diversity", g.diversity, real.diversity, t.diversity, l.diversity, "diversity");
  row("foot skating share", g.foot_skating, real.foot_skating, t.foot_skating, l.foot_skating, nullptr);
  row("floating share (> 5 cm)", g.floating, real.floating, t.floating, l.floating, nullptr);
  row("penetration share (< -2 cm)", g.penetration, real.penetration, t.penetration, l.penetration, nullptr);
  add("Frechet distance              %.3f (held-out real vs training real: %.3f; ratio %.2f)", frechet, frechet_baseline, frechet_ratio());
  if (has_long) add("; last 128 of long: %.3f (ratio %.2f)", frechet_long, frechet_baseline > 0 ? frechet_long / frechet_baseline : 0);
  out += "\n";
  add("bone-length error             mean %.2f %%, max %.2f %% (%s)\n", bone_error_mean * 100, bone_error_max * 100,
      bones_from_files ? "the files read back" : "the model's own output, before any fit");
  add("pose fit error                mean %.1f mm, max %.1f mm", fit_error_mean * 1000, fit_error_max * 1000);
  return out;
}

}  // namespace mtk::vrnn
