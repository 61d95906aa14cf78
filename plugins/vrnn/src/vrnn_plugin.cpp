// The VRNN synthesizer of Murakami and Ikuzawa: `mtk synth vrnn`, and its tasks (train,
// eval, features, bench-train, bench-generate) for `mtk train|eval|features|bench`.
#include "dataset.hpp"
#include "evaluation.hpp"
#include "generate.hpp"
#include "plot.hpp"
#include "training.hpp"

#include "../model/batch.hpp"

#include <mtk/plugin/registry.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ostream>
#include <thread>
#include <unistd.h>

namespace mtk::vrnn {

namespace {

using Clock = std::chrono::steady_clock;

const OptionSpec model_option{"model", OptionType::path, "", "model file (default: the bundled model)"};
const OptionSpec map_option{"map", OptionType::string, "auto", "joint map: a retarget preset (cmu-asf, hdm05, cmu-mb, cmu-daz, cmu-max, cmu-asf-hip, mixamo) or a map file"};
const OptionSpec threads_option{"threads", OptionType::integer, "1", "threads"};
const OptionSpec rates_option{"rates", OptionType::string, "",
                              "frame rate overrides for sets whose headers state a wrong one: FPS for every file, or PATH=FPS[;PATH=FPS...] "
                              "for the files under PATH (a file or folder; the longest match wins), e.g. "
                              "../shared/data/cmu-bvh/beemsoft-salsa=60; eval uses the model's own unless given"};
// 8 Hz brings the bundled model's jerk to that of real motion (see its model card).
const OptionSpec smooth_option{"smooth", OptionType::number, "8",
                               "zero-phase low-pass of generated positions, cutoff in Hz (0: off): the jitter remedy, see the model card"};

Model model_from(const Options& options) {
  return options.has("model") && !options.get("model").empty() ? load_model(options.get("model")) : bundled_model();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

int positive(const Options& o, const std::string& key, long long max = 1 << 24) {
  const long long v = o.get_int(key);
  if (v < 1 || v > max) throw Error(ErrorCode::usage, "--" + key + " must be between 1 and " + std::to_string(max) + " (got " + std::to_string(v) + ")");
  return static_cast<int>(v);
}

void write_features(const std::vector<double>& features, int frames, const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != "csv" && ext != "npy") throw Error(ErrorCode::usage, "features are written as .csv or .npy", SourceLocation{path.string(), 0, 0});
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
    // NumPy format 1.0: magic, header length, a dict padded so the data start 64-aligned.
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (" + std::to_string(frames) + ", " + std::to_string(feature_dims) + "), }";
    const std::size_t total = 10 + header.size() + 1;
    header.append((64 - total % 64) % 64, ' ');
    header += '\n';
    out.write("\x93NUMPY\x01\x00", 8);
    const std::uint16_t length = static_cast<std::uint16_t>(header.size());
    out.put(static_cast<char>(length & 0xff)).put(static_cast<char>(length >> 8));
    out << header;
    out.write(reinterpret_cast<const char*>(features.data()), static_cast<std::streamsize>(features.size() * sizeof(double)));
  }
  sink.commit();
}

class VrnnSynthesizer : public Synthesizer {
 public:
  VrnnSynthesizer()
      : Synthesizer(PluginInfo{"vrnn", "human motion VRNN (Murakami and Ikuzawa), trained on CMU mocap; tasks: train, eval, features, plot, bench-train, bench-generate",
                               {},
                               {model_option, smooth_option}}) {}

  std::vector<Clip> synthesize(const SynthesisRequest& request) const override {
    const Model model = model_from(request.options);
    const double smooth = request.options.get_number("smooth");
    if (smooth < 0 || smooth >= feature_fps / 2) throw Error(ErrorCode::usage, "smooth must be a cutoff between 0 and 15 Hz (30 fps)");
    const Eigen::MatrixXd features = generate_features(model, request.count, request.frames, request.seed);
    std::vector<Clip> clips;
    double worst = 0, mean = 0;
    for (int i = 0; i < request.count; ++i) {
      const Eigen::RowVectorXd row = features.row(i);
      std::vector<Vec3> positions = positions_from_features(row.data(), request.frames, start_frame());
      smooth_positions(positions, request.frames, smooth);
      PoseFit fit = fit_pose(model, positions, request.frames);
      fit.clip.metadata.properties.push_back({"vrnn seed", std::to_string(request.seed)});
      fit.clip.metadata.properties.push_back({"vrnn sequence", std::to_string(i)});
      fit.clip.metadata.properties.push_back({"pose fit mean error (m)", std::to_string(fit.mean_error)});
      fit.clip.metadata.properties.push_back({"pose fit max error (m)", std::to_string(fit.max_error)});
      worst = std::max(worst, fit.max_error);
      mean += fit.mean_error / request.count;
      clips.push_back(std::move(fit.clip));
    }
    char text[160];
    std::snprintf(text, sizeof text, "pose fit to the rig skeleton: mean joint error %.1f mm, max %.1f mm", mean * 1000, worst * 1000);
    request.diagnostics.note(text);
    return clips;
  }

  std::vector<TaskInfo> tasks() const override {
    return {
        {"train", "train a model: mtk train vrnn --data DIR [--data DIR...] -o MODEL",
         {map_option, rates_option,
          {"epochs", OptionType::integer, "2000", "epochs (the paper: 2000)"},
          {"batch", OptionType::integer, "1600", "windows per batch (the paper: 1600; capped at the training set)"},
          {"lr", OptionType::number, "0.001", "Adam learning rate"},
          {"seed", OptionType::integer, "1", "seed of initialization, shuffling and noise, 0 or more (same seed and data: identical model)", {}, 0},
          threads_option,
          {"resume", OptionType::path, "", "continue from this checkpoint"},
          {"checkpoint", OptionType::path, "", "checkpoint file (default: MODEL.ckpt)"},
          {"checkpoint_every", OptionType::integer, "50", "epochs between checkpoints"},
          {"log", OptionType::path, "", "CSV training log (default: MODEL.csv)"},
          {"hidden", OptionType::integer, "32", "LSTM hidden size"},
          {"latent", OptionType::integer, "8", "latent size"},
          {"feature1", OptionType::integer, "48", "width of f1 and f'1"},
          {"feature2", OptionType::integer, "32", "width of f2 (x'')"},
          {"decoder", OptionType::integer, "32", "width of psi"},
          {"decoder_uses_h", OptionType::boolean, "true", "psi sees [z_t, h_{t-1}] (false: z_t only)"},
          {"first_prior", OptionType::choice, "standard", "prior at t = 0: standard N(0, I) (the paper) or network (the PyTorch reference)", {"standard", "network"}},
          {"kl_weight", OptionType::number, "1", "weight of the KL term"},
          {"kl_warmup", OptionType::integer, "0", "epochs over which the KL weight ramps up from 0"},
          {"window", OptionType::integer, "128", "window length, frames"},
          {"hop", OptionType::integer, "64", "hop between windows, frames"}}},
        {"eval", "evaluate a model on data: test-split losses and generated-vs-real motion statistics",
         {model_option, map_option, rates_option, threads_option, smooth_option,
          {"samples", OptionType::integer, "0", "generated windows (0: as many as test windows)"},
          {"seed", OptionType::integer, "1", "seed of the generated windows, 0 or more", {}, 0},
          {"json", OptionType::boolean, "false", "one JSON line instead of a table"}}},
        {"features", "the paper's 58 features per frame of a clip, as CSV or .npy", {map_option}},
        {"plot", "training curves of a training log (CSV) as PNG, SVG or PDF", {{"size", OptionType::string, "900x600", "picture size WxH"}}},
        {"bench-train", "training speed: frame-steps per second (one JSON line)",
         {{"batch", OptionType::integer, "1600", "windows per batch"}, threads_option, {"seconds", OptionType::number, "5", "timed seconds"},
          {"tile", OptionType::integer, "16", "sequences per tile of work"}}},
        {"bench-generate", "generation latency: milliseconds for COUNT sequences of FRAMES (one JSON line)",
         {model_option, {"count", OptionType::integer, "1", "sequences"}, {"frames", OptionType::integer, "128", "frames"},
          {"repeat", OptionType::integer, "200", "timed runs (median reported)"}}},
    };
  }

  void run_task(const std::string& task, const TaskRequest& request) const override {
    if (task == "train") train_task(request);
    else if (task == "eval") eval_task(request);
    else if (task == "features") features_task(request);
    else if (task == "plot") plot_task(request);
    else if (task == "bench-train") bench_train(request);
    else if (task == "bench-generate") bench_generate(request);
  }

 private:
  static void train_task(const TaskRequest& r) {
    const Options& o = r.options;
    if (r.output.empty()) throw Error(ErrorCode::usage, "name the model file to write: -o MODEL");
    DataOptions data_options;
    data_options.map = o.get("map");
    data_options.rates = parse_rate_overrides(o.has("rates") ? o.get("rates") : std::string());
    data_options.window = positive(o, "window", 100000);
    data_options.hop = positive(o, "hop", 100000);
    TrainingOptions t;
    t.dims.h = positive(o, "hidden", 4096), t.dims.z = positive(o, "latent", 4096), t.dims.f1 = positive(o, "feature1", 4096);
    t.dims.f2 = positive(o, "feature2", 4096), t.dims.psi = positive(o, "decoder", 4096), t.dims.decoder_uses_h = o.get_bool("decoder_uses_h");
    t.standard_first_prior = o.get("first_prior") == "standard";
    t.epochs = positive(o, "epochs", 10000000), t.batch = positive(o, "batch", 10000000), t.threads = positive(o, "threads", 1024);
    t.learning_rate = o.get_number("lr");
    if (!(t.learning_rate > 0)) throw Error(ErrorCode::usage, "--lr must be positive");
    t.kl_weight = o.get_number("kl_weight");
    if (!(t.kl_weight >= 0)) throw Error(ErrorCode::usage, "--kl-weight must not be negative");
    t.kl_warmup = static_cast<int>(o.get_int("kl_warmup"));
    t.seed = static_cast<std::uint64_t>(o.get_int("seed"));
    t.checkpoint_every = static_cast<int>(o.get_int("checkpoint_every"));
    t.output = r.output;
    t.checkpoint = o.has("checkpoint") && !o.get("checkpoint").empty() ? std::filesystem::path(o.get("checkpoint")) : std::filesystem::path(r.output.string() + ".ckpt");
    t.log = o.has("log") && !o.get("log").empty() ? std::filesystem::path(o.get("log")) : std::filesystem::path(r.output).replace_extension(".csv");
    if (o.has("resume") && !o.get("resume").empty()) t.resume = o.get("resume");

    const auto start = Clock::now();
    Dataset data = load_dataset(r.registry, r.inputs, data_options, r.diagnostics, isatty(STDERR_FILENO) ? &r.progress : nullptr);
    const double load_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    std::size_t frames = 0;
    for (const auto& c : data.clips) frames += static_cast<std::size_t>(c.frames);
    r.progress << "data: " << data.clips.size() << " clips, " << frames << " frames at 30 fps, windows " << data.train.size() << " train / "
               << data.validation.size() << " validation / " << data.test.size() << " test"
               << (data.skipped.empty() ? "" : ", " + std::to_string(data.skipped.size()) + " files skipped") << "\n";
    Model model = train(data, t, r.progress, isatty(STDERR_FILENO) != 0);
    const Matrix<float> validation = window_matrix(data, data.validation, model), test = window_matrix(data, data.test, model);
    const LossSummary val = evaluate_loss(model, validation, data.window, t.threads), tst = evaluate_loss(model, test, data.window, t.threads);
    const Matrix<float> train_windows = window_matrix(data, data.train, model);
    const LossSummary trn = evaluate_loss(model, train_windows, data.window, t.threads);
    nlohmann::json files = nlohmann::json::array();
    for (const auto& c : data.clips) files.push_back(c.source);
    model.record["data"] = files;
    model.record["skipped"] = data.skipped;
    model.record["frames"] = frames;
    model.record["windows"] = {{"train", data.train.size()}, {"validation", data.validation.size()}, {"test", data.test.size()}};
    model.record["window"] = data.window;
    model.record["hop"] = data_options.hop;
    if (o.has("rates") && !o.get("rates").empty()) model.record["rates"] = o.get("rates");  // eval reads the data as training did
    model.record["map"] = data_options.map;
    model.record["load_seconds"] = load_seconds;
    model.record["losses_per_sequence"] = {
        {"train", {{"loss", trn.loss}, {"reconstruction", trn.reconstruction}, {"kl", trn.kl}}},
        {"validation", {{"loss", val.loss}, {"reconstruction", val.reconstruction}, {"kl", val.kl}}},
        {"test", {{"loss", tst.loss}, {"reconstruction", tst.reconstruction}, {"kl", tst.kl}}}};
    save_model(model, r.output);
    char line[200];
    std::snprintf(line, sizeof line, "best epoch %d: loss per window train %.2f, validation %.2f, test %.2f\n", model.record["best_epoch"].get<int>(),
                  trn.loss, val.loss, tst.loss);
    r.progress << line << "wrote " << r.output.string() << "\n";
  }

  static void eval_task(const TaskRequest& r) {
    const Model model = model_from(r.options);
    DataOptions data_options;
    data_options.map = r.options.get("map");
    std::string rates = r.options.has("rates") ? r.options.get("rates") : std::string();
    if (rates.empty() && model.record.contains("rates") && model.record["rates"].is_string()) rates = model.record["rates"].get<std::string>();
    data_options.rates = parse_rate_overrides(rates);
    if (model.record.contains("window")) data_options.window = model.record["window"].get<int>();
    if (model.record.contains("hop")) data_options.hop = model.record["hop"].get<int>();
    Dataset data = load_dataset(r.registry, r.inputs, data_options, r.diagnostics, isatty(STDERR_FILENO) ? &r.progress : nullptr);
    EvaluationOptions e;
    e.threads = positive(r.options, "threads", 1024);
    e.samples = static_cast<int>(r.options.get_int("samples"));
    e.seed = static_cast<std::uint64_t>(r.options.get_int("seed"));
    e.smooth_hz = r.options.get_number("smooth");
    const Evaluation result = evaluate(model, data, e);
    r.out << (r.options.get_bool("json") ? result.to_json().dump() : result.to_table()) << "\n";
  }

  static void features_task(const TaskRequest& r) {
    if (r.inputs.size() != 1 || r.output.empty()) throw Error(ErrorCode::usage, "features: one input clip and -o OUT.csv|OUT.npy");
    Clip clip = r.registry.import_file(r.inputs[0], {}, {}, r.diagnostics);
    const RigMotion rig = to_rig(r.registry, std::move(clip), r.options.get("map"), r.diagnostics);
    if (rig.frames() == 0) throw Error(ErrorCode::bad_input, "the clip has no frames", SourceLocation{r.inputs[0].string(), 0, 0});
    write_features(compute_features(rig), rig.frames(), r.output);
  }

  static void plot_task(const TaskRequest& r) {
    if (r.inputs.size() != 1 || r.output.empty()) throw Error(ErrorCode::usage, "plot: one training log and -o OUT.png|svg|pdf");
    const std::string size = r.options.get("size");
    int width = 0, height = 0;
    char tail = 0;
    if (std::sscanf(size.c_str(), "%dx%d%c", &width, &height, &tail) != 2 || width < 200 || height < 150 || width > 10000 || height > 10000)
      throw Error(ErrorCode::usage, "size must be WxH between 200x150 and 10000x10000 (got '" + size + "')");
    plot_training_log(r.inputs[0], r.output, width, height);
  }

  static void bench_train(const TaskRequest& r) {
    const int batch = positive(r.options, "batch", 1000000), threads = positive(r.options, "threads", 1024), tile = positive(r.options, "tile", 100000);
    const double seconds = r.options.get_number("seconds");
    const Layout layout{Dims{}};
    Buffer<float> params(layout.size());
    Random init(1, stream_init, 0);
    initialize(layout, params.data(), init);
    const int steps = 128;
    Matrix<float> windows(batch, steps * feature_dims);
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
    std::snprintf(line, sizeof line, "{\"benchmark\":\"vrnn-train\",\"batch\":%d,\"threads\":%d,\"tile\":%d,\"seq_len\":%d,\"steps\":%zu,\"frame_steps_per_s\":%.0f}",
                  batch, threads, tile, steps, rates.size(), median(rates));
    r.out << line << "\n";
  }

  static void bench_generate(const TaskRequest& r) {
    const Model model = model_from(r.options);
    const int count = positive(r.options, "count", 100000), frames = positive(r.options, "frames", 1000000), repeat = positive(r.options, "repeat", 1000000);
    std::vector<double> ms;
    for (int k = 0; k <= repeat; ++k) {
      const auto t0 = Clock::now();
      const Eigen::MatrixXd features = generate_features(model, count, frames, static_cast<std::uint64_t>(k));
      const double dt = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (k > 0) ms.push_back(dt);
      if (!features.allFinite()) throw Error(ErrorCode::internal, "generation produced non-finite values");
    }
    // The whole path to clips, timed once for the record.
    const auto t0 = Clock::now();
    const Eigen::MatrixXd features = generate_features(model, count, frames, 0);
    for (int i = 0; i < count; ++i) {
      const Eigen::RowVectorXd row = features.row(i);
      fit_pose(model, positions_from_features(row.data(), frames, start_frame()), frames);
    }
    const double to_clips = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    char line[256];
    std::snprintf(line, sizeof line, "{\"benchmark\":\"vrnn-generate\",\"count\":%d,\"frames\":%d,\"repeat\":%d,\"ms\":%.4f,\"ms_to_clips\":%.3f}", count, frames,
                  repeat, median(ms), to_clips);
    r.out << line << "\n";
  }
};

}  // namespace

}  // namespace mtk::vrnn

MTK_PLUGIN(vrnn, "1.0.0") { registry.add(std::make_shared<mtk::vrnn::VrnnSynthesizer>()); }
