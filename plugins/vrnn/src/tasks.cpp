#include "tasks.hpp"

#include <mtk/npy.hpp>
#include "actions.hpp"
#include "dataset.hpp"
#include "evaluation.hpp"
#include "generate.hpp"
#include "plot.hpp"
#include "settings.hpp"
#include "steer.hpp"
#include "steer_eval.hpp"
#include "training.hpp"

#include "../model/batch.hpp"

#include <mtk/ops/retarget.hpp>
#include <mtk/plugin/input.hpp>
#include <mtk/signal.hpp>
#include <mtk/threads.hpp>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <thread>

namespace mtk::vrnn {

namespace {

using Clock = std::chrono::steady_clock;

// What `mtk synth vrnn` is to be given by an evaluation: the model and generation options
// it was given, and `more`.
void pass_generation_options(const Options& given, OptionValues& synthesis, std::initializer_list<const char*> more) {
  std::vector<std::string> keys = {"model"};
  for (const OptionSpec& spec : generation_options()) keys.push_back(spec.name);
  keys.insert(keys.end(), more.begin(), more.end());
  for (const std::string& key : keys)
    if (given.has(key)) synthesis[key] = given.get(key);
}

void write_features(const std::vector<double>& features, int frames, const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != "csv" && ext != "npy")
    throw Error(ErrorCode::usage, "features are written as .csv or .npy", SourceLocation{path.string(), 0, 0});
  FileOutputSink sink(path);
  std::ostream& out = sink.stream();
  if (ext == "csv") {
    const auto names = feature_names();
    for (std::size_t k = 0; k < names.size(); ++k) out << (k ? "," : "") << names[k];
    out << "\n";
    char number[32];
    for (int f = 0; f < frames; ++f) {
      for (int k = 0; k < feature_dims; ++k) {
        std::snprintf(number, sizeof number, "%.9g", features[static_cast<std::size_t>(f) * feature_dims + static_cast<std::size_t>(k)]);
        out << (k ? "," : "") << number;
      }
      out << "\n";
    }
  } else {
    out << npy::header("<f8", {static_cast<std::size_t>(frames), static_cast<std::size_t>(feature_dims)});
    out.write(reinterpret_cast<const char*>(features.data()), static_cast<std::streamsize>(features.size() * sizeof(double)));
  }
  sink.commit();
}

void train_task(const TaskRequest& r) {
  const Options& o = r.options;
  if (r.output.empty()) throw Error(ErrorCode::usage, "name the model file to write: -o MODEL");
  const bool paper = o.get("preset") == "paper";
  // An option left out takes the preset's value (preset_defaults).
  auto text = [&](const char* key) { return preset_text(o, key, paper); };
  auto integer = [&](const char* key) { return static_cast<int>(o.has(key) ? o.get_int(key) : std::stoll(text(key))); };
  auto number = [&](const char* key) { return o.has(key) ? o.get_number(key) : parse_double(text(key)); };
  auto boolean = [&](const char* key) { return o.has(key) ? o.get_bool(key) : text(key) == "true"; };
  DataOptions data_options;
  data_options.map = o.get("map");
  data_options.rates = parse_rate_overrides(o.has("rates") ? o.get("rates") : std::string());
  data_options.window = integer("window");
  data_options.hop = integer("hop");
  data_options.mirror = boolean("mirror");
  TrainingOptions t;
  t.kind = text("features") == "positions" ? FeatureKind::positions : FeatureKind::rotations;
  // The preset's contacts go with rotation features; asked for with positions, they are an error.
  const bool contacts = o.has("contacts") ? o.get_bool("contacts") : boolean("contacts") && t.kind == FeatureKind::rotations;
  if (contacts && t.kind != FeatureKind::rotations) throw Error(ErrorCode::usage, "contacts are learned with rotation features only");
  t.controls = o.get_bool("controls");
  if (t.controls && t.kind != FeatureKind::rotations) throw Error(ErrorCode::usage, "steering is learned with rotation features only");
  t.dims.h = integer("hidden"), t.dims.z = integer("latent"), t.dims.f1 = integer("feature1");
  t.dims.f2 = integer("feature2"), t.dims.psi = integer("decoder"), t.dims.decoder_uses_h = o.get_bool("decoder_uses_h");
  t.standard_first_prior = o.get("first_prior") == "standard";
  t.epochs = integer("epochs"), t.batch = integer("batch"), t.threads = positive(o, "threads", 1024);
  t.learning_rate = o.get_number("lr");
  t.kl_weight = number("kl_weight");
  t.kl_warmup = integer("kl_warmup");
  t.sampling = number("sampling");
  t.sampling_start = integer("sampling_start");
  t.sampling_ramp = integer("sampling_ramp");
  t.keep_last = text("keep") == "last";
  t.average_from = integer("average_from");
  if (t.average_from > t.epochs) {
    if (o.has("average_from")) throw Error(ErrorCode::usage, "average_from is past the last epoch");
    t.average_from = 0;  // the preset's epoch, past a shorter run: no averaging
  }
  t.seed = static_cast<std::uint64_t>(o.get_int("seed"));
  t.checkpoint_every = static_cast<int>(o.get_int("checkpoint_every"));
  t.output = r.output;
  t.observer = r.observer;
  t.checkpoint = o.has("checkpoint") && !o.get("checkpoint").empty() ? std::filesystem::path(o.get("checkpoint"))
                                                                     : std::filesystem::path(r.output.string() + ".ckpt");
  t.log = o.has("log") && !o.get("log").empty() ? std::filesystem::path(o.get("log"))
                                                : std::filesystem::path(r.output).replace_extension(".csv");
  if (o.has("resume") && !o.get("resume").empty()) t.resume = o.get("resume");
  const int start_count = static_cast<int>(o.get_int("starts")), start_length = static_cast<int>(o.get_int("start_frames"));
  if (start_length > data_options.window) throw Error(ErrorCode::usage, "start_frames must not exceed the window");

  const auto start = Clock::now();
  Dataset data = load_dataset(r.registry, r.input, data_options, r.diagnostics, isatty(STDERR_FILENO) ? &r.progress : nullptr);
  const double load_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::size_t frames = 0, clips = 0;  // of the real clips, not their mirror images
  for (const auto& c : data.clips)
    if (!c.mirrored) frames += static_cast<std::size_t>(c.frames), ++clips;
  r.progress << "data: " << clips << " clips" << (data_options.mirror ? " (and their mirror images)" : "") << ", " << frames
             << " frames at 30 fps, split by clip: windows " << data.train.size() << " train / " << data.validation.size()
             << " validation / " << data.test.size() << " test"
             << (data.skipped.empty() ? "" : ", " + std::to_string(data.skipped.size()) + " files skipped") << "\n";
  if (t.kind == FeatureKind::rotations) use_rotation_features(data, rig_rest_offsets(data), contacts);
  nlohmann::json action_record;
  if (o.has("actions") && !o.get("actions").empty()) {
    const ActionTable table = read_action_table(o.get("actions"));
    const LearnedActions learned = label_clips(data, table, minimum_action_windows);
    t.actions = learned.names;
    if (t.actions.empty())
      throw Error(ErrorCode::bad_input,
                  "no action has " + std::to_string(minimum_action_windows) + " training windows among the labelled clips",
                  SourceLocation{table.source.string(), 0, 0});
    action_record = {{"labels", table.source.filename().string()}, {"actions", t.actions}};
    for (std::size_t a = 0; a < t.actions.size(); ++a) {
      int clip_count = 0;
      for (const auto& c : data.clips) clip_count += c.action == static_cast<int>(a) && !c.mirrored;
      action_record["clips"][t.actions[a]] = clip_count;
      action_record["train_windows"][t.actions[a]] = learned.train_windows[a];
    }
    for (const auto& c : data.clips)  // eval's classifier learns from the same labels
      if (c.action >= 0 && !c.mirrored) action_record["sources"][c.source] = t.actions[static_cast<std::size_t>(c.action)];
    r.progress << "actions: " << nlohmann::json(action_record["train_windows"]).dump() << " training windows\n";
  }
  Model model = train(data, t, r.progress, isatty(STDERR_FILENO) != 0);
  pick_starts(data, model, start_count, start_length, t.seed);
  const Matrix<float> validation = window_matrix(data, data.validation, model), test = window_matrix(data, data.test, model);
  const LossSummary val = evaluate_loss(model, validation, data.window, t.threads),
                    tst = evaluate_loss(model, test, data.window, t.threads);
  const Matrix<float> train_windows = window_matrix(data, data.train, model);
  const LossSummary trn = evaluate_loss(model, train_windows, data.window, t.threads);
  nlohmann::json files = nlohmann::json::array();
  for (const auto& c : data.clips) files.push_back(c.source);
  model.record["data"] = files;
  model.record["skipped"] = data.skipped;
  model.record["frames"] = frames;
  model.record["windows"] = {{"train", data.train.size()}, {"validation", data.validation.size()}, {"test", data.test.size()}};
  model.record["split"] = {{"by", "clip"}, {"validation", data.sources(data.validation)}, {"test", data.sources(data.test)}};
  model.record["preset"] = o.get("preset");
  model.record["features"] = feature_kind_name(model.kind);
  model.record["contacts"] = model.contacts;
  if (model.controls) model.record["controls"] = true;
  if (!model.actions.empty()) model.record["actions"] = action_record;
  model.record["mirror"] = data_options.mirror;
  model.record["kl_weight"] = t.kl_weight;
  model.record["smooth_hz"] = number("smooth");
  model.record["temperature"] = number("temperature");
  model.record["window"] = data.window;
  model.record["hop"] = data_options.hop;
  if (o.has("rates") && !o.get("rates").empty()) model.record["rates"] = o.get("rates");  // eval reads the data as training did
  model.record["map"] = data_options.map;
  model.record["load_seconds"] = load_seconds;
  model.record["losses_per_sequence"] = {{"train", {{"loss", trn.loss}, {"reconstruction", trn.reconstruction}, {"kl", trn.kl}}},
                                         {"validation", {{"loss", val.loss}, {"reconstruction", val.reconstruction}, {"kl", val.kl}}},
                                         {"test", {{"loss", tst.loss}, {"reconstruction", tst.reconstruction}, {"kl", tst.kl}}}};
  save_model(model, r.output);
  char line[200];
  std::snprintf(line, sizeof line, "kept the %s (best on validation: %d): loss per window train %.2f, validation %.2f, test %.2f\n",
                model.record["kept"].get<std::string>().c_str(), model.record["best_epoch"].get<int>(), trn.loss, val.loss, tst.loss);
  r.progress << line << "wrote " << r.output.string() << "\n";
  if (r.observer)
    r.observer->result(nlohmann::json({{"model", r.output.string()},
                                       {"kept", model.record["kept"]},
                                       {"best_epoch", model.record["best_epoch"]},
                                       {"losses_per_sequence", model.record["losses_per_sequence"]}})
                           .dump());
}

void eval_task(const TaskRequest& r) {
  const std::string task = r.options.get("task");
  const Model model = model_from(r.options, task == "action" ? "action" : task != "motion" ? "steer" : "cmu");
  DataOptions data_options;
  data_options.map = r.options.get("map");
  std::string rates = r.options.has("rates") ? r.options.get("rates") : std::string();
  if (rates.empty() && model.record.contains("rates") && model.record["rates"].is_string())
    rates = model.record["rates"].get<std::string>();
  data_options.rates = parse_rate_overrides(rates);
  // Every model is measured on the same windows, whatever it trained on.
  data_options.window = positive(r.options, "window", 100000);
  data_options.hop = data_options.window / 2;
  if (task == "action") data_options.window = classifier_window, data_options.hop = classifier_hop;  // every clip the classifier reads
  if (model.record.contains("split") && model.record["split"].is_object()) {
    data_options.test_sources = model.record["split"].value("test", std::vector<std::string>{});
    data_options.validation_sources = model.record["split"].value("validation", std::vector<std::string>{});
  }
  data_options.keep_clips = true;
  Dataset data = load_dataset(r.registry, r.input, data_options, r.diagnostics, isatty(STDERR_FILENO) ? &r.progress : nullptr);
  if (task != "motion") {
    SteerEvaluationOptions s;
    s.registry = &r.registry;
    s.diagnostics = &r.diagnostics;
    pass_generation_options(r.options, s.synthesis_options, {"map", "candidates", "guidance"});
    if (!r.options.has("model")) s.synthesis_options["model"] = task == "action" ? "action" : "steer";
    s.threads = positive(r.options, "threads", 1024);
    s.synthesis_options["threads"] = std::to_string(s.threads);
    s.seed = static_cast<std::uint64_t>(r.options.get_int("seed"));
    if (r.options.get_int("samples") > 0) s.samples = static_cast<int>(r.options.get_int("samples"));
    if (r.options.has("save") && !r.options.get("save").empty()) s.save = r.options.get("save");
    const nlohmann::json report = task == "inbetween" ? evaluate_inbetween(model, data, s)
                                  : task == "path"    ? evaluate_path(model, data, s)
                                                      : evaluate_actions(model, data, s);
    r.out << (r.options.get_bool("json") ? report.dump() : steer_table(report)) << "\n";
    if (r.observer) r.observer->result(report.dump());
    return;
  }
  EvaluationOptions e;
  e.registry = &r.registry;
  e.synthesizer = &r.registry.synthesizer("vrnn");
  e.diagnostics = &r.diagnostics;
  // What `mtk synth vrnn` would be given: the same model and generation settings.
  pass_generation_options(r.options, e.synthesis_options, {});
  e.synthesis_options["threads"] = std::to_string(positive(r.options, "threads", 1024));
  if (r.options.has("save") && !r.options.get("save").empty()) e.save = r.options.get("save");
  e.threads = positive(r.options, "threads", 1024);
  e.samples = static_cast<int>(r.options.get_int("samples"));
  e.seed = static_cast<std::uint64_t>(r.options.get_int("seed"));
  e.smooth_hz = smoothing(r.options, model);
  e.ground = r.options.get_bool("ground");
  e.temperature = temperature_of(r.options, model);
  e.long_frames = static_cast<int>(r.options.get_int("long_frames"));
  e.long_samples = static_cast<int>(r.options.get_int("long_samples"));
  const Evaluation result = evaluate(model, data, e);
  r.out << (r.options.get_bool("json") ? result.to_json().dump() : result.to_table()) << "\n";
  if (r.observer) r.observer->result(result.to_json().dump());
}

void features_task(const TaskRequest& r) {
  const std::vector<InputFile> files = expand_inputs(r.registry, r.input);
  if (files.size() != 1 || r.output.empty()) throw Error(ErrorCode::usage, "features: one input clip and -o OUT.csv|OUT.npy");
  Clip clip = read_input(r.registry, r.input, files[0].path, r.diagnostics);
  const RigMotion rig = to_rig(std::move(clip), r.options.get("map"));
  if (rig.frames() == 0) throw Error(ErrorCode::bad_input, "the clip has no frames", SourceLocation{files[0].path.string(), 0, 0});
  write_features(compute_features(rig), rig.frames(), r.output);
}

void plot_task(const TaskRequest& r) {
  if (r.input.paths.size() != 1 || r.output.empty()) throw Error(ErrorCode::usage, "plot: one training log and -o OUT.png|svg|pdf");
  const std::string size = r.options.get("size");
  int width = 0, height = 0;
  char tail = 0;
  if (std::sscanf(size.c_str(), "%dx%d%c", &width, &height, &tail) != 2 || width < 200 || height < 150 || width > 10000 || height > 10000)
    throw Error(ErrorCode::usage, "size must be WxH between 200x150 and 10000x10000 (got '" + size + "')");
  plot_training_log(r.input.paths[0], r.output, width, height);
}

void bench_train(const TaskRequest& r) {
  const int batch = positive(r.options, "batch", 1000000), threads = positive(r.options, "threads", 1024),
            tile = positive(r.options, "tile", 100000);
  const double seconds = r.options.get_number("seconds");
  // The sizes f1,f2,z,h,psi as the PyTorch reference's --sizes spells them; x follows the features.
  Dims dims;
  dims.x = feature_count(r.options.get("features") == "positions" ? FeatureKind::positions : FeatureKind::rotations);
  if (std::sscanf(r.options.get("sizes").c_str(), "%d,%d,%d,%d,%d", &dims.f1, &dims.f2, &dims.z, &dims.h, &dims.psi) != 5 ||
      std::min({dims.f1, dims.f2, dims.z, dims.h, dims.psi}) < 1 || std::max({dims.f1, dims.f2, dims.z, dims.h, dims.psi}) > 4096)
    throw Error(ErrorCode::usage, "sizes must be f1,f2,z,h,psi, each 1 to 4096 (got '" + r.options.get("sizes") + "')");
  const Layout layout{dims};
  Buffer<float> params(layout.size());
  Random init(1, stream_init, 0);
  initialize(layout, params.data(), init);
  const int steps = positive(r.options, "steps", 100000);
  Matrix<float> windows(batch, steps * dims.x);
  Random data_rng(2, stream_training_noise, 0);
  fill_normal(windows, data_rng);
  BatchTrainer<float> trainer(layout, steps, tile, threads);
  Adam<float> adam;
  Buffer<float> grads;
  std::vector<double> rates;
  const auto start = Clock::now();
  for (int k = 0; k < 1000000; ++k) {
    const auto t0 = Clock::now();
    trainer.gradient(params, grads, windows, 1, static_cast<std::uint64_t>(k), 1.0f, true);
    adam.step(params, grads);
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (k > 0) rates.push_back(static_cast<double>(batch) * steps / dt);  // the first step warms caches and allocations
    if (k > 1 && std::chrono::duration<double>(Clock::now() - start).count() > seconds) break;
  }
  char line[256];
  std::snprintf(line, sizeof line,
                "{\"benchmark\":\"vrnn-train\",\"x\":%d,\"sizes\":\"%d,%d,%d,%d,%d\",\"batch\":%d,\"threads\":%d,\"tile\":%d,\"seq_len\":"
                "%d,\"steps\":%zu,"
                "\"frame_steps_per_s\":%.0f}",
                dims.x, dims.f1, dims.f2, dims.z, dims.h, dims.psi, batch, threads, tile, steps, rates.size(), median(rates));
  r.out << line << "\n";
  if (r.observer) r.observer->result(line);
}

// The past and the target are the model's own motion (a free generation on the rig), so
// the benchmark needs no data; the path is a 10 s line at 1.3 m/s.
void bench_steer(const TaskRequest& r) {
  const Model model = model_from(r.options, "steer");
  require_controls(model, "bench-steer");
  const int frames = positive(r.options, "frames", 100000), repeat = positive(r.options, "repeat", 1000000);
  GenerationSettings settings;
  settings.threads = positive(r.options, "threads", 1024);
  settings.temperature = temperature_of(r.options, model);
  settings.decode = DecodeOptions{.smooth_hz = smoothing(r.options, model), .ground = true};
  const Eigen::MatrixXd free = generate_features(model, 1, frames + 12, 1, {}, 0, 1.0, 1);
  const Clip motion = decode_features(model, free.data(), frames + 12, start_frame(), settings.decode).clip;
  const RigMotion all = rig_positions(motion, "the benchmark's clip");
  RigMotion past = all, target = all;
  past.positions.assign(all.positions.begin(), all.positions.begin() + 10 * rig_joints);
  target.positions.assign(all.positions.begin() + static_cast<std::ptrdiff_t>(10 + frames) * rig_joints,
                          all.positions.begin() + static_cast<std::ptrdiff_t>(11 + frames) * rig_joints);
  GroundPath line;
  for (int k = 0; k <= 100; ++k) line.t.push_back(k / 10.0), line.x.push_back(0), line.z.push_back(0.13 * k);
  const std::vector<BodyFrame> path = path_frames(line, 300 + path_frames_beyond, 0);
  std::vector<double> between_ms, path_ms;
  for (int k = 0; k <= repeat; ++k) {
    settings.seed = static_cast<std::uint64_t>(k);
    const auto t0 = Clock::now();
    const std::vector<Clip> a = inbetween(model, past, target, frames, 10, false, settings);
    const auto t1 = Clock::now();
    const std::vector<Clip> b = follow_path(model, path, 300, settings);
    const auto t2 = Clock::now();
    if (a.size() != 1 || b.size() != 1) throw Error(ErrorCode::internal, "steering made no clip");
    if (k == 0) continue;  // the first run untimed
    between_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    path_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  char line_text[320];
  std::snprintf(line_text, sizeof line_text,
                "{\"benchmark\":\"vrnn-steer\",\"frames\":%d,\"threads\":%d,\"repeat\":%d,\"ms_inbetween\":%.4f,"
                "\"ms_path_10s\":%.4f,\"path_times_real_time\":%.1f}",
                frames, settings.threads, repeat, median(between_ms), median(path_ms), 10000.0 / median(path_ms));
  r.out << line_text << "\n";
  if (r.observer) r.observer->result(line_text);
}

void bench_generate(const TaskRequest& r) {
  const Model model = model_from(r.options);
  const int count = positive(r.options, "count", 100000), frames = positive(r.options, "frames", 1000000),
            repeat = positive(r.options, "repeat", 1000000);
  const int threads = threads_of(r.options);
  // The model alone, and the whole path to clips (decoding, smoothing, grounding and foot
  // locking) run by run: medians of each, the first run untimed.
  const DecodeOptions decode{.smooth_hz = smoothing(r.options, model), .ground = true};
  std::vector<double> model_ms, decode_ms, whole_ms;
  for (int k = 0; k <= repeat; ++k) {
    const auto t0 = Clock::now();
    const Eigen::MatrixXd features = generate_features(model, count, frames, static_cast<std::uint64_t>(k), {}, 0, 1.0, threads);
    const auto t1 = Clock::now();
    [[maybe_unused]] const std::vector<Decoded> clips = decode_sequences(model, features, frames, start_frame(), decode, threads);
    const auto t2 = Clock::now();
    if (!features.allFinite()) throw Error(ErrorCode::internal, "generation produced non-finite values");
    if (k == 0) continue;
    model_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    decode_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    whole_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
  }
  char line[320];
  std::snprintf(line, sizeof line,
                "{\"benchmark\":\"vrnn-generate\",\"count\":%d,\"frames\":%d,\"threads\":%d,\"repeat\":%d,\"ms\":%.4f,\"ms_decode\":%.4f,"
                "\"ms_to_clips\":%.4f}",
                count, frames, threads, repeat, median(model_ms), median(decode_ms), median(whole_ms));
  r.out << line << "\n";
  if (r.observer) r.observer->result(line);
}

// eval's options: synth's generation options among its own.
std::vector<OptionSpec> eval_options() {
  std::vector<OptionSpec> options = {model_option, map_option, rates_option, threads_option};
  options.insert(options.end(), generation_options().begin(), generation_options().end());
  const std::vector<OptionSpec> more = {
      {"candidates", OptionType::integer, "", "--task inbetween: as mtk synth vrnn --candidates"},
      {.name = "guidance", .type = OptionType::number, .help = "--task action: as mtk synth vrnn --guidance", .minimum = 0, .maximum = 20},
      {"samples", OptionType::integer, "0", "generated windows (0: as many as test windows, at least 1024)", {}, 0, 1000000},
      {"window", OptionType::integer, "128", "frames per compared window", {}, 8, 100000},
      {"long_frames", OptionType::integer, "1000", "length of the long-horizon generations (0: none)", {}, 0, 1000000},
      {"long_samples", OptionType::integer, "64", "long-horizon generations", {}, 0, 100000},
      {"seed", OptionType::integer, "1", "seed of the generated windows, 0 or more", {}, 0},
      {"save", OptionType::path, "", "keep the BVH files measured in this folder (generated/, long/, real/, train/)"},
      {"json", OptionType::boolean, "false", "one JSON line instead of a table"},
      {"task",
       OptionType::choice,
       "motion",
       "what to measure: motion (free generation against real motion), inbetween (the LAFAN1 protocol on held-out clips, "
       "beside zero-velocity and interpolation baselines) or path (a line and a circle followed); inbetween and path use the "
       "model steer unless --model says; action (generated clips of each action labelled by a classifier trained on real "
       "clips; the model action unless --model says)",
       {"motion", "inbetween", "path", "action"}}};
  options.insert(options.end(), more.begin(), more.end());
  return options;
}

}  // namespace

std::vector<TaskInfo> vrnn_tasks() {
  return {
      {"train",
       "train a model: mtk train vrnn --data DIR [--data DIR...] -o MODEL [--preset paper]",
       {map_option,
        rates_option,
        {"preset",
         OptionType::choice,
         "cmu",
         "what the options left out default to: cmu (the bundled default model) or paper (the paper's model and training)",
         {"cmu", "paper"}},
        {"features",
         OptionType::choice,
         "",
         "frame features: rotations (6-D joint rotations, rigid bones) or positions (the paper's 58); " + preset_note("features"),
         {"rotations", "positions"}},
        {"contacts", OptionType::boolean, "",
         "the model also learns which feet are planted (rotation features; " + preset_note("contacts") +
             "), and generation locks the feet it plants"},
        {"controls", OptionType::boolean, "false",
         "the model also learns steering: in-betweening to a target frame and following a path (rotation features; "
         "the bundled steer model)"},
        {"actions", OptionType::path, "",
         "the model also learns actions: a table of trial or folder -> action (tab-separated key, action; "
         "plugins/vrnn/models/cmu_actions.tsv labels CMU's trials from their descriptions); generation then takes --action"},
        {"epochs", OptionType::integer, "", "epochs (" + preset_note("epochs") + ")", {}, 1, 10000000},
        {"batch", OptionType::integer, "", "windows per batch, capped at the training set (" + preset_note("batch") + ")", {}, 1, 10000000},
        {"lr", OptionType::number, "0.001", "Adam learning rate", {}, 1e-9, 10},
        {"seed",
         OptionType::integer,
         "1",
         "seed of initialization, shuffling and noise, 0 or more (same seed and data: identical model)",
         {},
         0},
        threads_option,
        {"resume", OptionType::path, "", "continue from this checkpoint"},
        {"checkpoint", OptionType::path, "", "checkpoint file (default: MODEL.ckpt)"},
        {"checkpoint_every", OptionType::integer, "50", "epochs between checkpoints"},
        {"log", OptionType::path, "", "CSV training log (default: MODEL.csv)"},
        {"hidden", OptionType::integer, "", "LSTM hidden size (" + preset_note("hidden") + ")", {}, 1, 4096},
        {"latent", OptionType::integer, "", "latent size (" + preset_note("latent") + ")", {}, 1, 4096},
        {"feature1", OptionType::integer, "", "width of f1 and f'1 (" + preset_note("feature1") + ")", {}, 1, 4096},
        {"feature2", OptionType::integer, "", "width of f2, x'' (" + preset_note("feature2") + ")", {}, 1, 4096},
        {"decoder", OptionType::integer, "", "width of psi (" + preset_note("decoder") + ")", {}, 1, 4096},
        {"decoder_uses_h", OptionType::boolean, "true", "psi sees [z_t, h_{t-1}] (false: z_t only)"},
        {"first_prior",
         OptionType::choice,
         "standard",
         "prior at t = 0: standard N(0, I) (the paper) or network (the PyTorch reference)",
         {"standard", "network"}},
        {"kl_weight", OptionType::number, "", "weight of the KL term (" + preset_note("kl_weight") + ")", {}, 0, 1e6},
        {"kl_warmup",
         OptionType::integer,
         "",
         "epochs over which the KL weight ramps up from 0 (" + preset_note("kl_warmup") + ")",
         {},
         0,
         10000000},
        {"mirror", OptionType::boolean, "", "add every clip mirrored left to right (" + preset_note("mirror") + ")"},
        {"sampling",
         OptionType::number,
         "",
         "scheduled sampling: the share of steps whose LSTM reads the model's own prediction, reached after the ramp (" +
             preset_note("sampling") + ")",
         {},
         0,
         1},
        {"sampling_start",
         OptionType::integer,
         "",
         "epoch where scheduled sampling starts (" + preset_note("sampling_start") + ")",
         {},
         0,
         10000000},
        {"keep",
         OptionType::choice,
         "",
         "parameters kept: best (epoch on validation) or last (scheduled sampling raises the teacher-forced loss; " + preset_note("keep") +
             ")",
         {"best", "last"}},
        {"sampling_ramp",
         OptionType::integer,
         "",
         "epochs over which it rises to its share (" + preset_note("sampling_ramp") + ")",
         {},
         1,
         10000000},
        {"average_from",
         OptionType::integer,
         "",
         "keep the average of the parameters at the end of every epoch from this one on (stochastic weight averaging; 0: off; " +
             preset_note("average_from") + "; the preset's is off if training ends before it)",
         {},
         0,
         10000000},
        {"smooth",
         OptionType::number,
         "",
         "the low-pass cutoff (Hz) generation uses unless told, recorded in the model (" + preset_note("smooth") + ")",
         {},
         0,
         14.9},
        {"temperature",
         OptionType::number,
         "",
         "the latent noise scale generation uses unless told, recorded in the model (" + preset_note("temperature") + ")",
         {},
         0,
         10},
        {"starts", OptionType::integer, "128", "snippets of training frames stored for generation to start from (0: none)", {}, 0, 100000},
        {"start_frames", OptionType::integer, "8", "frames per start snippet", {}, 1, 100000},
        {"window", OptionType::integer, "", "window length, frames (" + preset_note("window") + ")", {}, 2, 100000},
        {"hop", OptionType::integer, "", "hop between windows, frames (" + preset_note("hop") + ")", {}, 1, 100000}},
       &train_task},
      {"eval", "evaluate a model on data: test-split losses, and the BVH files mtk synth writes against held-out clips converted to BVH",
       eval_options(), &eval_task},
      {"features", "the paper's 58 features per frame of a clip, as CSV or .npy", {map_option}, &features_task},
      {"plot",
       "training curves of a training log (CSV) as PNG, SVG or PDF",
       {{"size", OptionType::string, "900x600", "picture size WxH"}},
       &plot_task},
      {"bench-train",
       "training speed: frame-steps per second (one JSON line)",
       {{"batch", OptionType::integer, "1600", "windows per batch"},
        threads_option,
        {"seconds", OptionType::number, "5", "timed seconds"},
        {"sizes", OptionType::string, "48,32,8,32,32", "layer sizes f1,f2,z,h,psi (the paper's; the bundled cmu model: 128,64,16,128,64)"},
        {"features", OptionType::choice, "positions", "frame features: positions (58) or rotations (88)", {"positions", "rotations"}},
        {"steps", OptionType::integer, "128", "frames per window"},
        {"tile", OptionType::integer, "16", "sequences per tile of work"}},
       &bench_train},
      {"bench-generate",
       "generation latency: milliseconds for COUNT sequences of FRAMES (one JSON line)",
       {model_option,
        smooth_option,
        {"count", OptionType::integer, "1", "sequences"},
        {"frames", OptionType::integer, "128", "frames"},
        {"repeat", OptionType::integer, "200", "timed runs (median reported)"},
        generation_threads_option},
       &bench_generate},
      {"bench-steer",
       "steering latency: milliseconds for one in-between transition of FRAMES and for a 10 s path, to clips (one JSON line)",
       {{"model", OptionType::path, "steer", "a model that learned steering (default: the bundled steer)"},
        {"frames", OptionType::integer, "30", "transition frames"},
        {"repeat", OptionType::integer, "200", "timed runs (median reported)"},
        {"threads", OptionType::integer, "1", "threads", {}, 1, 1024}},
       &bench_steer},
  };
}

}  // namespace mtk::vrnn
