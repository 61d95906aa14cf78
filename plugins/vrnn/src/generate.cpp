#include "generate.hpp"

#include "../model/batch.hpp"

#include <mtk/fk.hpp>
#include <mtk/signal.hpp>

#include <algorithm>

namespace mtk::vrnn {

int start_of(const Model& model, std::uint64_t seed, int sequence) {
  const int n = model.start_count();
  if (n == 0) return -1;
  // A shuffle of the starts by the seed: sequences 0..n-1 of one seed all start
  // differently, and sequence i's start does not depend on how many are drawn.
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) order[static_cast<std::size_t>(k)] = k;
  Random rng(seed, stream_starts, 1);
  for (std::size_t k = order.size() - 1; k > 0; --k) std::swap(order[k], order[static_cast<std::size_t>(rng.next() % (k + 1))]);
  return order[static_cast<std::size_t>(sequence % n)];
}

Eigen::MatrixXd generate_features(const Model& model, int count, int frames, std::uint64_t seed, const std::vector<double>& prime, int prime_frames,
                                  double temperature) {
  const Layout layout = model.layout();
  const Dims& d = layout.dims();
  Matrix<float> eps(count, static_cast<Eigen::Index>(frames) * d.z), row(1, static_cast<Eigen::Index>(frames) * d.z), out;
  for (int i = 0; i < count; ++i) {
    Random rng(seed, stream_generation_noise, static_cast<std::uint64_t>(i));  // sequence i's noise alone
    fill_normal(row, rng);
    eps.row(i) = row * static_cast<float>(temperature);
  }
  Matrix<float> starts;
  int steps = 0;
  if (!prime.empty() && prime_frames > 0) {
    steps = prime_frames;
    starts.resize(count, static_cast<Eigen::Index>(steps) * d.x);
    for (int t = 0; t < steps; ++t)
      for (int k = 0; k < d.x; ++k) {
        const double v = prime[static_cast<std::size_t>(t) * static_cast<std::size_t>(d.x) + static_cast<std::size_t>(k)];
        starts.col(static_cast<Eigen::Index>(t) * d.x + k).setConstant(static_cast<float>((v - model.mean[static_cast<std::size_t>(k)]) / model.stdev[static_cast<std::size_t>(k)]));
      }
  } else if (model.start_count() > 0) {
    steps = model.start_frames;
    const Eigen::Index width = static_cast<Eigen::Index>(steps) * d.x;
    starts.resize(count, width);
    for (int i = 0; i < count; ++i)
      starts.row(i) = Eigen::Map<const RowVector<float>>(model.starts.data() + static_cast<std::size_t>(start_of(model, seed, i)) * static_cast<std::size_t>(width), width);
  }
  Generator<float> generator(layout, count);
  generator.run(model.params.data(), eps, frames, model.config.standard_first_prior, out, steps > 0 ? &starts : nullptr, steps);
  Eigen::MatrixXd features = out.cast<double>();
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < d.x; ++k) {
      auto column = features.col(static_cast<Eigen::Index>(t) * d.x + k);
      column = column * model.stdev[static_cast<std::size_t>(k)] + Eigen::VectorXd::Constant(count, model.mean[static_cast<std::size_t>(k)]);
    }
  return features;
}

void smooth_positions(std::vector<Vec3>& positions, int frames, double cutoff_hz) {
  if (cutoff_hz <= 0 || frames < 2) return;
  Eigen::MatrixXd columns(frames, 3 * rig_joints);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < rig_joints; ++j) columns.block<1, 3>(f, 3 * j) = positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)].transpose();
  filtfilt(butterworth_lowpass(2, cutoff_hz, feature_fps), columns, feature_fps, cutoff_hz);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < rig_joints; ++j) positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)] = columns.block<1, 3>(f, 3 * j).transpose();
}

void smooth_features(double* rows, int frames, int dims, double cutoff_hz) {
  if (cutoff_hz <= 0 || frames < 2) return;
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> map(rows, frames, dims);
  Eigen::MatrixXd columns = map;
  filtfilt(butterworth_lowpass(2, cutoff_hz, feature_fps), columns, feature_fps, cutoff_hz);
  map = columns;
}

void ground_feet(Clip& clip, double floor) {
  const int frames = clip.motion.frame_count(), joints = clip.skeleton.size();
  if (frames == 0) return;
  const std::vector<Vec3> p = world_positions(clip);
  constexpr int feet[] = {left_foot, left_toe, right_foot, right_toe};
  constexpr double still = 0.45;  // m/s: a planted foot joint moves slower than this
  auto at = [&](int f, int j) -> const Vec3& { return p[static_cast<std::size_t>(f) * static_cast<std::size_t>(joints) + static_cast<std::size_t>(j)]; };
  std::vector<double> low(static_cast<std::size_t>(frames)), shift(static_cast<std::size_t>(frames), 0.0);
  std::vector<char> slow(static_cast<std::size_t>(frames), 0);
  std::vector<double> speed(static_cast<std::size_t>(frames), 0.0);
  std::vector<int> contacts;
  for (int f = 0; f < frames; ++f) {
    int lowest = feet[0];
    for (int j : feet)
      if (at(f, j).y() < at(f, lowest).y()) lowest = j;
    low[static_cast<std::size_t>(f)] = at(f, lowest).y() - floor;
    const int g = f > 0 ? f - 1 : std::min(1, frames - 1);
    speed[static_cast<std::size_t>(f)] = (at(f, lowest) - at(g, lowest)).norm() * feature_fps;
  }
  // Motion whose feet never stand still (generated feet may slide) is grounded at its
  // slowest third of frames.
  std::vector<double> sorted = speed;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(frames / 3), sorted.end());
  const double threshold = std::max(still, sorted[static_cast<std::size_t>(frames / 3)]);
  for (int f = 0; f < frames; ++f) slow[static_cast<std::size_t>(f)] = speed[static_cast<std::size_t>(f)] <= threshold;
  // A contact is also near the lowest the feet get within half a second: the slow apex of
  // a jump is no contact.
  constexpr int reach = 15;
  constexpr double band = 0.05;
  for (int f = 0; f < frames; ++f) {
    double local = low[static_cast<std::size_t>(f)];
    for (int g = std::max(0, f - reach); g < std::min(frames, f + reach + 1); ++g) local = std::min(local, low[static_cast<std::size_t>(g)]);
    if (slow[static_cast<std::size_t>(f)] && low[static_cast<std::size_t>(f)] <= local + band) contacts.push_back(f);
  }
  if (contacts.empty()) {
    const double lowest = *std::min_element(low.begin(), low.end());
    std::fill(shift.begin(), shift.end(), -lowest);
  } else {
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      const int a = contacts[k], b = k + 1 < contacts.size() ? contacts[k + 1] : frames;
      const double from = -low[static_cast<std::size_t>(a)];
      const double to = b < frames ? -low[static_cast<std::size_t>(b)] : from;
      for (int f = a; f < b; ++f) shift[static_cast<std::size_t>(f)] = from + (to - from) * (f - a) / std::max(1, b - a);
    }
    for (int f = 0; f < contacts.front(); ++f) shift[static_cast<std::size_t>(f)] = -low[static_cast<std::size_t>(contacts.front())];
    if (frames >= 8) {
      Eigen::MatrixXd column = Eigen::Map<Eigen::VectorXd>(shift.data(), frames);
      filtfilt(butterworth_lowpass(2, 3.0, feature_fps), column, feature_fps, 3.0);
      Eigen::Map<Eigen::VectorXd>(shift.data(), frames) = column;
    }
  }
  for (int f = 0; f < frames; ++f) {
    double s = std::max(shift[static_cast<std::size_t>(f)], -low[static_cast<std::size_t>(f)]);  // never below the floor
    clip.motion.translation(f, 0).y() += s;
  }
}

std::pair<double, double> bone_length_error(const RestOffsets& rest, const std::vector<Vec3>& positions) {
  const std::size_t frames = positions.size() / rig_joints;
  double sum = 0, worst = 0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < frames; ++f)
    for (int j = 1; j < rig_joints; ++j) {
      const double rest_length = rest[static_cast<std::size_t>(j)].norm();
      if (rest_length < 1e-6) continue;
      const Vec3& a = positions[f * rig_joints + static_cast<std::size_t>(j)];
      const Vec3& b = positions[f * rig_joints + static_cast<std::size_t>(rig_parents[static_cast<std::size_t>(j)])];
      const double e = std::abs((a - b).norm() - rest_length) / rest_length;
      sum += e, worst = std::max(worst, e), ++n;
    }
  return {n ? sum / static_cast<double>(n) : 0.0, worst};
}

Decoded decode_features(const Model& model, const double* rows, int frames, const BodyFrame& first, const DecodeOptions& options) {
  Decoded out;
  const int dims = model.config.dims.x;
  if (model.kind == FeatureKind::rotations) {
    std::vector<double> smoothed(rows, rows + static_cast<std::size_t>(frames) * static_cast<std::size_t>(dims));
    smooth_features(smoothed.data(), frames, dims, options.smooth_hz);
    out.clip = clip_from_rotation_features(smoothed.data(), frames, model.rest_offsets, first);
    out.raw_positions = world_positions(out.clip);
  } else {
    out.raw_positions = positions_from_features(rows, frames, first);
    std::vector<Vec3> positions = out.raw_positions;
    smooth_positions(positions, frames, options.smooth_hz);
    PoseFit fit = fit_pose(model.rest_offsets, positions, frames);
    out.fit_mean = fit.mean_error, out.fit_max = fit.max_error;
    out.clip = std::move(fit.clip);
  }
  std::tie(out.bone_mean, out.bone_max) = bone_length_error(model.rest_offsets, out.raw_positions);
  if (options.ground) ground_feet(out.clip, first.origin.y());
  return out;
}

}  // namespace mtk::vrnn
