#include "training.hpp"

#include "../model/batch.hpp"
#include "actions.hpp"
#include "controls.hpp"

#include <mtk/error.hpp>
#include <mtk/io.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <ostream>

namespace mtk::vrnn {

namespace {

using Clock = std::chrono::steady_clock;

std::string duration_text(double seconds) {
  char text[32];
  const long s = std::lround(seconds);
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  return text;
}

}  // namespace

RestOffsets rig_rest_offsets(const Dataset& data) {
  std::array<double, rig_joints> length{};
  std::array<Vec3, rig_joints> mean_offset{};
  mean_offset.fill(Vec3::Zero());
  std::size_t frames = 0;
  for (const auto& c : data.clips) {
    for (int j = 1; j < rig_joints; ++j) length[static_cast<std::size_t>(j)] += c.bone_length[static_cast<std::size_t>(j)] * c.frames;
    RigMotion rig;
    rig.positions = c.positions;
    const std::vector<BodyFrame> body = body_frames(rig);
    for (int f = 0; f < c.frames; ++f) {
      const Mat3 to_body = body[static_cast<std::size_t>(f)].rotation.transpose();
      auto at = [&](int j) { return c.positions[static_cast<std::size_t>(f) * rig_joints + static_cast<std::size_t>(j)]; };
      for (int j = 1; j < rig_joints; ++j)
        mean_offset[static_cast<std::size_t>(j)] += to_body * (at(j) - at(rig_parents[static_cast<std::size_t>(j)]));
    }
    frames += static_cast<std::size_t>(c.frames);
  }
  std::array<Vec3, rig_joints> out{};
  out.fill(Vec3::Zero());
  const Vec3 body_to_world(-1, 1, 1);  // body x is the right side, world +X the left when facing +Z
  // Limbs: the mean bone length along a straight rest direction. The hips, spine, neck,
  // head and shoulder bones: the mean offset itself (in the body frame), not the mean
  // length along its direction. Their directions differ between subjects and conversions,
  // and the mean length along the mean direction made the hips about 10 % wider than
  // the data's: 1.3 standard deviations of the hip joints' features, a tenth of the
  // Frechet distance to real motion.
  for (int j = 1; j < rig_joints; ++j) {
    const double l = length[static_cast<std::size_t>(j)] / static_cast<double>(frames);
    Vec3 direction;
    switch (j) {
      case left_leg:
      case left_foot:
      case right_leg:
      case right_foot:
        direction = Vec3(0, -1, 0);
        break;
      case left_fore_arm:
      case left_hand:
        direction = Vec3(1, 0, 0);
        break;
      case right_fore_arm:
      case right_hand:
        direction = Vec3(-1, 0, 0);
        break;
      case left_toe:
      case right_toe:
        direction = Vec3(0, -0.3, 1).normalized();
        break;
      default:
        out[static_cast<std::size_t>(j)] =
            mean_offset[static_cast<std::size_t>(j)].cwiseProduct(body_to_world) / static_cast<double>(frames);
        continue;
    }
    out[static_cast<std::size_t>(j)] = l * direction;
  }
  return out;
}

void fit_standardization(const Dataset& data, Model& model) {
  model.rest_offsets = rig_rest_offsets(data);
  if (data.kind != model.kind) throw Error(ErrorCode::internal, "the data hold other features than the model");
  const int dims = data.dims;
  std::vector<double> sum(static_cast<std::size_t>(dims), 0.0), sum2(static_cast<std::size_t>(dims), 0.0);
  double n = 0;
  for (const auto& w : data.train) {
    const double* x = data.frames_of(w);
    for (int t = 0; t < data.window; ++t)
      for (int k = 0; k < dims; ++k) {
        const double v = x[static_cast<std::size_t>(t) * static_cast<std::size_t>(dims) + static_cast<std::size_t>(k)];
        sum[static_cast<std::size_t>(k)] += v, sum2[static_cast<std::size_t>(k)] += v * v;
      }
    n += data.window;
  }
  model.mean.assign(static_cast<std::size_t>(dims), 0.0);
  model.stdev.assign(static_cast<std::size_t>(dims), 1.0);
  for (int k = 0; k < dims; ++k) {
    const double m = sum[static_cast<std::size_t>(k)] / n;
    const double var = std::max(0.0, sum2[static_cast<std::size_t>(k)] / n - m * m);
    model.mean[static_cast<std::size_t>(k)] = m;
    // A constant feature would divide by zero; it carries nothing, leave it unscaled.
    model.stdev[static_cast<std::size_t>(k)] = std::sqrt(var) > 1e-8 ? std::sqrt(var) : 1.0;
  }
  // Control columns are computed standardized (see controls.hpp): mean 0, deviation 1.
  model.mean.resize(static_cast<std::size_t>(model.config.dims.x), 0.0);
  model.stdev.resize(static_cast<std::size_t>(model.config.dims.x), 1.0);
}

void pick_starts(const Dataset& data, Model& model, int count, int frames, std::uint64_t seed) {
  model.starts.clear();
  model.start_frames = 0;
  if (count <= 0 || frames <= 0 || data.train.empty()) return;
  const int dims = data.dims, x_dims = model.config.dims.x;
  Random rng(seed, stream_starts, 0);
  model.start_frames = frames;
  model.starts.reserve(static_cast<std::size_t>(count) * static_cast<std::size_t>(frames) * static_cast<std::size_t>(x_dims));
  // A model with actions: the training windows of each action, drawn from in turn.
  std::vector<std::vector<Dataset::Window>> by_action(model.actions.size());
  for (const auto& w : data.train)
    if (const int a = data.clips[static_cast<std::size_t>(w.clip)].action; a >= 0 && !model.actions.empty())
      by_action[static_cast<std::size_t>(a)].push_back(w);
  model.start_actions.clear();
  for (int i = 0; i < count; ++i) {
    int action = -1;
    const std::vector<Dataset::Window>* pool = &data.train;
    if (!model.actions.empty()) {
      action = i % static_cast<int>(model.actions.size());
      if (by_action[static_cast<std::size_t>(action)].empty())
        action = -1;
      else
        pool = &by_action[static_cast<std::size_t>(action)];
      model.start_actions.push_back(action);
    }
    const Dataset::Window& w = (*pool)[static_cast<std::size_t>(rng.next() % pool->size())];
    const int offset = static_cast<int>(rng.next() % static_cast<std::uint64_t>(std::max(1, data.window - frames + 1)));
    const double* x = data.frames_of(w) + static_cast<std::size_t>(offset) * static_cast<std::size_t>(dims);
    for (int t = 0; t < frames; ++t) {
      for (int k = 0; k < dims; ++k) {
        const std::size_t at = static_cast<std::size_t>(t) * static_cast<std::size_t>(dims) + static_cast<std::size_t>(k);
        model.starts.push_back(
            static_cast<float>((x[at] - model.mean[static_cast<std::size_t>(k)]) / model.stdev[static_cast<std::size_t>(k)]));
      }
      model.starts.insert(model.starts.end(), static_cast<std::size_t>(x_dims - dims), 0.0f);  // no control asked
      write_action(model, action, model.starts.data() + model.starts.size() - static_cast<std::size_t>(x_dims));
    }
  }
}

Matrix<float> window_matrix(const Dataset& data, const std::vector<Dataset::Window>& windows, const Model& model,
                            std::uint64_t control_seed, std::uint64_t epoch) {
  const int dims = data.dims, x_dims = model.config.dims.x;
  Matrix<float> out(static_cast<Eigen::Index>(windows.size()), static_cast<Eigen::Index>(data.window) * x_dims);
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const double* x = data.frames_of(windows[i]);
    float* row = out.row(static_cast<Eigen::Index>(i)).data();
    for (int t = 0; t < data.window; ++t)
      for (int k = 0; k < dims; ++k) {
        const std::size_t at = static_cast<std::size_t>(t) * static_cast<std::size_t>(dims) + static_cast<std::size_t>(k);
        row[static_cast<std::size_t>(t) * static_cast<std::size_t>(x_dims) + static_cast<std::size_t>(k)] =
            static_cast<float>((x[at] - model.mean[static_cast<std::size_t>(k)]) / model.stdev[static_cast<std::size_t>(k)]);
      }
    if (model.controls) {
      // Each window's task from the seed, the epoch and the window alone.
      const Dataset::Window& w = windows[i];
      Random rng(control_seed, stream_controls,
                 (epoch << 40) ^ (static_cast<std::uint64_t>(w.clip) << 20) ^ static_cast<std::uint64_t>(w.first));
      ControlDraw draw;
      draw.task = rng.uniform();
      draw.pick = rng.next();
      window_controls(data, w.clip, w.first, model, draw, row + dims, x_dims);
    }
    if (!model.actions.empty()) {
      // Its own stream, so a model without actions trains on the draws it always had.
      const Dataset::Window& w = windows[i];
      Random rng(control_seed, stream_actions,
                 (epoch << 40) ^ (static_cast<std::uint64_t>(w.clip) << 20) ^ static_cast<std::uint64_t>(w.first));
      const int clip_action = data.clips[static_cast<std::size_t>(w.clip)].action;
      const int action = rng.uniform() < unasked_action_share ? -1 : clip_action;
      for (int t = 0; t < data.window; ++t)
        write_action(model, action, row + static_cast<std::size_t>(t) * static_cast<std::size_t>(x_dims));
    }
  }
  return out;
}

LossSummary evaluate_loss(const Model& model, const Matrix<float>& windows, int window, int threads) {
  const Layout layout = model.layout();
  BatchTrainer<float> trainer(layout, window, 64, threads);
  TileLoss l = trainer.loss(model.params, windows, 0, stream_validation_noise, 0, static_cast<float>(model.kl_weight),
                            model.config.standard_first_prior);
  return {l.reconstruction + model.kl_weight * l.kl, l.reconstruction, l.kl};
}

Model train(const Dataset& data, const TrainingOptions& options, std::ostream& progress, bool interactive) {
  Model model;
  model.kind = options.kind;
  model.contacts = data.contacts;
  model.config.dims = options.dims;
  model.controls = options.controls;
  if (model.controls && options.kind != FeatureKind::rotations)
    throw Error(ErrorCode::usage, "steering controls are learned with rotation features only");
  model.config.dims.x = feature_count(options.kind, data.contacts);
  if (model.config.dims.x != data.dims) throw Error(ErrorCode::internal, "the data's features are not of the model's kind");
  if (model.controls) model.config.dims.x += control_columns, model.config.dims.inputs_only = control_columns;
  model.actions = options.actions;
  model.config.dims.x += static_cast<int>(model.actions.size());
  model.config.dims.inputs_only += static_cast<int>(model.actions.size());
  model.config.standard_first_prior = options.standard_first_prior;
  model.kl_weight = options.kl_weight;
  fit_standardization(data, model);
  const Layout layout = model.layout();
  model.params.assign(layout.size(), 0.0f);
  {
    Random init(options.seed, stream_init, 0);
    initialize(layout, model.params.data(), init);
  }
  Adam<float> adam;
  adam.learning_rate = options.learning_rate;
  int first_epoch = 0;
  double best_validation = std::numeric_limits<double>::infinity();
  int best_epoch = -1;
  Buffer<float> best = model.params;
  // Running mean of the end-of-epoch parameters (weight averaging), in float like the
  // parameters, so a checkpoint holds it exactly and a resumed run ends bit-identical.
  Buffer<float> average;
  long long averaged_epochs = 0;
  double previous_seconds = 0;

  if (options.resume) {
    Model checkpoint = load_model(*options.resume);
    const std::string what = options.resume->string();
    if (checkpoint.layout().size() != layout.size() || checkpoint.config.dims.h != options.dims.h ||
        checkpoint.config.dims.z != options.dims.z)
      throw Error(ErrorCode::usage, "checkpoint has other model sizes than the options", SourceLocation{what, 0, 0});
    for (int k = 0; k < data.dims; ++k)
      if (checkpoint.kind != model.kind ||
          std::abs(checkpoint.mean[static_cast<std::size_t>(k)] - model.mean[static_cast<std::size_t>(k)]) >
              1e-9 * (1 + std::abs(model.mean[static_cast<std::size_t>(k)])))
        throw Error(ErrorCode::usage, "the training data differ from the checkpoint's (other standardization): pass the same --data",
                    SourceLocation{what, 0, 0});
    if (!checkpoint.extra.count("adam_m") || !checkpoint.extra.count("adam_v") || !checkpoint.extra.count("best"))
      throw Error(ErrorCode::bad_input, "not a training checkpoint (no optimizer state)", SourceLocation{what, 0, 0});
    model.params = checkpoint.params;
    adam.m = checkpoint.extra.at("adam_m");
    adam.v = checkpoint.extra.at("adam_v");
    best = checkpoint.extra.at("best");
    try {
      adam.steps = checkpoint.state.at("adam_steps").get<std::uint64_t>();
      first_epoch = checkpoint.state.at("epoch").get<int>();
      best_validation = checkpoint.state.at("best_validation").get<double>();
      best_epoch = checkpoint.state.at("best_epoch").get<int>();
      previous_seconds = checkpoint.state.value("seconds", 0.0);
      averaged_epochs = checkpoint.state.value("averaged_epochs", 0LL);
      (void)checkpoint.state.value("average_from", 0);
    } catch (const nlohmann::json::exception& e) {
      throw Error(ErrorCode::bad_input, std::string("checkpoint training state is incomplete: ") + e.what(), SourceLocation{what, 0, 0});
    }
    if (first_epoch < 0 || best_epoch < 0 || averaged_epochs < 0)
      throw Error(ErrorCode::bad_input, "checkpoint training state holds negative epochs", SourceLocation{what, 0, 0});
    if (checkpoint.state.value("average_from", 0) != options.average_from)
      throw Error(ErrorCode::usage,
                  "the checkpoint averages parameters from epoch " + std::to_string(checkpoint.state.value("average_from", 0)) +
                      " (0: not at all), the options from " + std::to_string(options.average_from) + ": pass the same --average_from",
                  SourceLocation{what, 0, 0});
    if (averaged_epochs > 0) {
      if (!checkpoint.extra.count("average"))
        throw Error(ErrorCode::bad_input, "checkpoint counts averaged epochs but holds no average", SourceLocation{what, 0, 0});
      average = checkpoint.extra.at("average");
    }
    if (adam.m.size() != layout.size() || adam.v.size() != layout.size() || best.size() != layout.size() ||
        (averaged_epochs > 0 && average.size() != layout.size()))
      throw Error(ErrorCode::bad_input, "checkpoint optimizer state has the wrong size", SourceLocation{what, 0, 0});
  }

  const Matrix<float> validation = window_matrix(data, data.validation, model);
  const int n = static_cast<int>(data.train.size());
  const int batch = std::min(options.batch, n);
  BatchTrainer<float> trainer(layout, data.window, options.tile, options.threads);
  Buffer<float> grads;
  std::vector<int> order(static_cast<std::size_t>(n));
  Matrix<float> batch_windows;
  std::vector<Dataset::Window> chosen;

  std::ofstream log;
  if (!options.log.empty()) {
    log.open(options.log, first_epoch > 0 ? std::ios::app : std::ios::trunc);
    if (!log) throw Error(ErrorCode::io, "cannot write the training log", SourceLocation{options.log.string(), 0, 0});
    if (first_epoch == 0) log << "epoch,loss,reconstruction,kl,kl_weight,val_loss,val_reconstruction,val_kl,frames_per_s,seconds\n";
  }
  auto save_checkpoint = [&](int epoch, double seconds) {
    if (options.checkpoint.empty()) return;
    Model c = model;
    c.extra = {{"adam_m", adam.m}, {"adam_v", adam.v}, {"best", best}};
    if (averaged_epochs > 0) c.extra["average"] = average;
    c.state = {
        {"epoch", epoch},     {"adam_steps", adam.steps},           {"best_validation", best_validation},  {"best_epoch", best_epoch},
        {"seconds", seconds}, {"averaged_epochs", averaged_epochs}, {"average_from", options.average_from}};
    save_model(c, options.checkpoint);
  };

  const auto start = Clock::now();
  double train_seconds = 0;
  LossSummary last{};
  for (int epoch = first_epoch; epoch < options.epochs; ++epoch) {
    const auto epoch_start = Clock::now();
    std::iota(order.begin(), order.end(), 0);
    Random shuffle(options.seed, stream_shuffle, static_cast<std::uint64_t>(epoch));
    for (std::size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[static_cast<std::size_t>(shuffle.next() % (i + 1))]);
    const double beta =
        options.kl_warmup > 0 ? options.kl_weight * std::min(1.0, static_cast<double>(epoch + 1) / options.kl_warmup) : options.kl_weight;
    const double sampling =
        options.sampling *
        std::clamp(static_cast<double>(epoch + 1 - options.sampling_start) / std::max(1, options.sampling_ramp), 0.0, 1.0);
    double rec = 0, kl = 0;
    int batches = 0;
    for (int first = 0; first + batch <= n; first += batch) {  // a ragged last batch is dropped (it changes each epoch)
      chosen.clear();
      for (int i = first; i < first + batch; ++i)
        chosen.push_back(data.train[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])]);
      batch_windows = window_matrix(data, chosen, model, options.seed, static_cast<std::uint64_t>(epoch) + 1);
      TileLoss l = trainer.gradient(model.params, grads, batch_windows, options.seed, adam.steps, static_cast<float>(beta),
                                    options.standard_first_prior, sampling);
      adam.step(model.params, grads);
      rec += l.reconstruction, kl += l.kl;
      ++batches;
    }
    for (float v : model.params)
      if (!std::isfinite(v))
        throw Error(ErrorCode::internal,
                    "training diverged (non-finite parameters) at epoch " + std::to_string(epoch + 1) + "; lower --lr");
    const double seconds = std::chrono::duration<double>(Clock::now() - epoch_start).count();
    train_seconds += seconds;
    last = {(rec + beta * kl) / batches, rec / batches, kl / batches};
    const LossSummary val = evaluate_loss(model, validation, data.window, options.threads);
    if (val.loss < best_validation) best_validation = val.loss, best_epoch = epoch + 1, best = model.params;
    if (options.average_from > 0 && epoch + 1 >= options.average_from) {
      if (averaged_epochs == 0) average.assign(model.params.size(), 0.0f);
      ++averaged_epochs;
      const float share = 1.0f / static_cast<float>(averaged_epochs);
      for (std::size_t k = 0; k < average.size(); ++k) average[k] += (model.params[k] - average[k]) * share;
    }
    const double fps = static_cast<double>(batches) * batch * data.window / seconds;
    const double elapsed = previous_seconds + std::chrono::duration<double>(Clock::now() - start).count();
    if (log) {
      char line[256];
      std::snprintf(line, sizeof line, "%d,%.6g,%.6g,%.6g,%.4g,%.6g,%.6g,%.6g,%.0f,%.2f\n", epoch + 1, last.loss, last.reconstruction,
                    last.kl, beta, val.loss, val.reconstruction, val.kl, fps, elapsed);
      log << line << std::flush;
    }
    const int done = epoch + 1 - first_epoch;
    const double eta = std::chrono::duration<double>(Clock::now() - start).count() / done * (options.epochs - epoch - 1);
    const bool show = interactive || done == 1 || (epoch + 1) % std::max(1, options.epochs / 20) == 0 || epoch + 1 == options.epochs;
    if (show || options.observer) {
      char line[256];
      std::snprintf(line, sizeof line, "epoch %d/%d  loss %.2f  rec %.2f  kl %.2f  val %.2f  %.0fk frames/s  ETA %s", epoch + 1,
                    options.epochs, last.loss, last.reconstruction, last.kl, val.loss, fps / 1000, duration_text(eta).c_str());
      if (show) progress << (interactive ? "\r" : "") << line << (interactive ? "  " : "\n") << std::flush;
      if (options.observer) options.observer->progress("epoch", epoch + 1, options.epochs, line);
    }
    if (options.checkpoint_every > 0 && (epoch + 1) % options.checkpoint_every == 0) save_checkpoint(epoch + 1, elapsed);
  }
  if (interactive) progress << "\n";
  const double total_seconds = previous_seconds + std::chrono::duration<double>(Clock::now() - start).count();
  save_checkpoint(options.epochs, total_seconds);

  if (averaged_epochs > 0)
    model.params = average;
  else if (!options.keep_last)
    model.params = best;
  model.extra.clear();
  model.state = nlohmann::json::object();
  model.record["best_epoch"] = best_epoch;
  model.record["kept"] = averaged_epochs > 0 ? "average of the last " + std::to_string(averaged_epochs) + " epochs"
                         : options.keep_last ? "last epoch"
                                             : "best epoch on validation";
  model.record["average_from"] = options.average_from;
  model.record["epochs"] = options.epochs;
  model.record["batch"] = batch;
  model.record["learning_rate"] = options.learning_rate;
  model.record["kl_warmup"] = options.kl_warmup;
  model.record["scheduled_sampling"] = {
      {"probability", options.sampling}, {"start_epoch", options.sampling_start}, {"ramp_epochs", options.sampling_ramp}};
  model.record["seed"] = options.seed;
  model.record["threads"] = options.threads;
  model.record["wall_seconds"] = total_seconds;
  model.record["train_seconds_this_run"] = train_seconds;
  if (options.epochs > first_epoch) model.record["final_train_loss"] = last.loss;  // a resume that ran no epoch has none
  return model;
}

}  // namespace mtk::vrnn
