// The VRNN synthesizer of Murakami and Ikuzawa: `mtk synth vrnn`, and its tasks (train,
// eval, features, bench-train, bench-generate) for `mtk train|eval|features|bench`.
#include <mtk/npy.hpp>
#include "actions.hpp"
#include "dataset.hpp"
#include "evaluation.hpp"
#include "generate.hpp"
#include "plot.hpp"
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
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string_view>
#include <thread>

namespace mtk::vrnn {

namespace {

using Clock = std::chrono::steady_clock;

const OptionSpec model_option{
    "model", OptionType::path, "",
    "model file, or a bundled model: cmu (the default: rotations, grounded), steer (cmu's sizes, also steered: the default with "
    "--target or --path), action (steer's, also actions: the default with --action) or paper (the paper's sizes and position "
    "features)"};
const OptionSpec map_option{
    "map", OptionType::string, "auto",
    "joint map: a retarget preset (" + retarget_preset_names() + ") or a map file; auto picks the preset that fits"};
const OptionSpec threads_option{"threads", OptionType::integer, "1", "threads"};
const OptionSpec rates_option{
    "rates", OptionType::string, "",
    "frame rate overrides for sets whose headers state a wrong one: FPS for every file, or PATH=FPS[;PATH=FPS...] "
    "for the files under PATH (a file or folder; the longest match wins), e.g. "
    "../shared/data/cmu-bvh/beemsoft-salsa=60; eval uses the model's own unless given"};
// Each model card chooses the cutoff that brings its jerk to that of real motion.
const OptionSpec smooth_option{
    .name = "smooth",
    .type = OptionType::number,
    .help = "zero-phase low-pass of generated motion, cutoff in Hz (0: off; default: the model's own, see its card)",
    .minimum = 0,
    .maximum = 14.9};
const OptionSpec temperature_option{
    .name = "temperature",
    .type = OptionType::number,
    .help = "scale of the latent noise (default: the model's own; 1 samples the learned prior as it is, lower is steadier)",
    .minimum = 0,
    .maximum = 10};
const OptionSpec smooth_trunk_option{
    .name = "smooth_trunk",
    .type = OptionType::number,
    .help = "rotation models: the low-pass cutoff of the hips, spine and neck rotations, Hz (0: as --smooth; default: the model's own)",
    .minimum = 0,
    .maximum = 14.9};
const OptionSpec latent_correlation_option{
    .name = "latent_correlation",
    .type = OptionType::number,
    .help =
        "correlation of the latent noise from one frame to the next, 0 to 0.99 (default: the model's own; 0 draws every frame "
        "anew, as the paper; higher is smoother, with the same variety)",
    .minimum = 0,
    .maximum = 0.99};
const OptionSpec generation_threads_option{
    .name = "threads",
    .type = OptionType::integer,
    .default_value = "0",
    .help =
        "threads generating and decoding (0: the thread budget, one per core unless MTK_THREADS says); the output does not depend on it",
    .minimum = 0,
    .maximum = 1024};
const OptionSpec ground_option{
    "ground", OptionType::boolean, "true",
    "put the feet on the floor (y = 0) where they stand still, never below it, and hold planted feet that slide (two-bone IK)"};

int threads_of(const Options& options) {
  const int n = static_cast<int>(options.get_int("threads"));
  return n > 0 ? n : static_cast<int>(std::min(thread_budget(), 1024u));
}

// `fallback`: the bundled model a request without --model gets (steer for steering, action
// for an action).
Model model_from(const Options& options, const char* fallback = "cmu") {
  const std::string name = options.has("model") ? options.get("model") : std::string();
  if (name.empty()) return bundled_model(fallback);
  if (name == "cmu" || name == "default") return bundled_model("cmu");
  if (name == "paper" || name == "steer" || name == "action") return bundled_model(name);
  return load_model(name);
}

bool asks_action(const Options& options) { return options.has("action") && !options.get("action").empty(); }
// The bundled model a request without --model gets.
const char* default_model(const Options& options, bool steered) { return asks_action(options) ? "action" : steered ? "steer" : "cmu"; }

// A generation setting: the option when given, else the model's recorded value, else `fallback`.
double setting(const Options& options, const char* option, const Model& model, const char* record_key, double fallback) {
  if (options.has(option)) return options.get_number(option);
  return model.record.value(record_key, fallback);
}

// The model's recommended cutoff unless one is given.
double smoothing(const Options& options, const Model& model) {
  return setting(options, "smooth", model, "smooth_hz", model.kind == FeatureKind::positions ? 8.0 : 0.0);
}
double trunk_smoothing(const Options& options, const Model& model) {
  return setting(options, "smooth_trunk", model, "trunk_smooth_hz", 0.0);
}
double temperature_of(const Options& options, const Model& model) { return setting(options, "temperature", model, "temperature", 1.0); }
double action_guidance_of(const Options& options, const Model& model) {
  return setting(options, "guidance", model, "action_guidance", default_action_guidance);
}
double latent_correlation_of(const Options& options, const Model& model) {
  return setting(options, "latent_correlation", model, "latent_correlation", 0.0);
}

// A clip's features of the model's kind, on the rig (a model with steering columns reads
// them as zeros: nothing asked).
std::vector<double> features_of(const Model& model, const RigMotion& rig) {
  std::vector<double> rows = model_features(model, rig);
  return model.controls || !model.actions.empty() ? with_controls(model, rows.data(), rig.frames()) : rows;
}

int positive(const Options& o, const std::string& key, long long max = 1 << 24) {
  const long long v = o.get_int(key);
  if (v < 1 || v > max)
    throw Error(ErrorCode::usage, "--" + key + " must be between 1 and " + std::to_string(max) + " (got " + std::to_string(v) + ")");
  return static_cast<int>(v);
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

// A long run is made this many clips at a time when they are handed on as made: as many
// as one batch-generation call takes, so runs up to it make the same bytes as before.
constexpr int clips_per_part = 4096;

const OptionSpec max_memory_spec{"max_memory", OptionType::number,
                                 "2048",       "megabytes the clips being made may take at once (the run is checked before it starts)",
                                 {},           1,
                                 1e7};

const OptionSpec planted_option{
    "planted", OptionType::boolean, "true",
    "a model that learned contacts: plant and lock the feet where it predicts contacts (false: where the generated feet "
    "stand still near the floor)"};
// What an option of `mtk train vrnn` left out takes under each preset: one table, which
// the help strings quote and train_task reads, so the two cannot disagree.
struct PresetDefault {
  std::string_view key, cmu, paper;
};
constexpr PresetDefault preset_defaults[] = {
    {"features", "rotations", "positions"},
    {"contacts", "true", "false"},
    {"epochs", "200", "2000"},
    {"batch", "32", "1600"},
    {"hidden", "128", "32"},
    {"latent", "16", "8"},
    {"feature1", "128", "48"},
    {"feature2", "64", "32"},
    {"decoder", "64", "32"},
    {"kl_weight", "0.75", "1"},
    {"kl_warmup", "50", "0"},
    {"mirror", "true", "false"},
    {"sampling", "1", "0"},
    {"sampling_start", "40", "0"},
    {"sampling_ramp", "80", "1"},
    {"keep", "last", "best"},
    {"average_from", "150", "0"},
    {"smooth", "5", "8"},
    {"temperature", "1.3", "1"},
    {"window", "64", "128"},
    {"hop", "16", "64"},
};
const PresetDefault& preset_default(std::string_view key) {
  for (const PresetDefault& d : preset_defaults)
    if (d.key == key) return d;
  throw Error(ErrorCode::internal, "no preset default for " + std::string(key));
}
// "preset cmu: 200, paper: 2000", for a help string.
std::string preset_note(std::string_view key) {
  const PresetDefault& d = preset_default(key);
  return "preset cmu: " + std::string(d.cmu) + ", paper: " + std::string(d.paper);
}
double parse_double(std::string_view text) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) throw Error(ErrorCode::internal, "not a number: " + std::string(text));
  return value;
}
// The text of an option as given, else the preset's default.
std::string preset_text(const Options& options, const std::string& key, bool paper) {
  if (options.has(key)) return options.get(key);
  const PresetDefault& d = preset_default(key);
  return std::string(paper ? d.paper : d.cmu);
}

double memory_budget_of(const Options& options) { return options.get_number("max_memory") * 1e6; }

class VrnnSynthesizer : public Synthesizer {
 public:
  VrnnSynthesizer()
      : Synthesizer(PluginInfo{
            "vrnn",
            "human motion VRNN (Murakami and Ikuzawa), trained on CMU mocap; tasks: train, eval, features, plot, bench-train, "
            "bench-generate",
            {},
            {model_option,
             smooth_option,
             smooth_trunk_option,
             temperature_option,
             latent_correlation_option,
             ground_option,
             planted_option,
             map_option,
             generation_threads_option,
             max_memory_spec,
             {"prime_frames", OptionType::integer, "16", "with --prime: how many of its last frames the model reads", {}, 1, 100000},
             {"keep_prime", OptionType::boolean, "true", "with --prime: the primed clip's frames start the output"},
             {"path", OptionType::path, "",
              "follow this path: a CSV with a header t,x,z (seconds; metres on the ground of the Y-up output, absolute: the first "
              "row is where the root starts); the model steer unless --model says"},
             {"action", OptionType::string, "",
              "generate this action, one the model learned (the bundled action model: walk, jump, kick, dance, martial_arts, "
              "balance); the model action unless --model says"},
             {.name = "guidance",
              .type = OptionType::number,
              .help = "with --action: how strongly generation follows it (classifier-free guidance; 1: the model as it is, 0: "
                      "none, the same; default: the model's own, else " +
                      number_text(default_action_guidance) + ")",
              .minimum = 0,
              .maximum = 20},
             {"candidates",
              OptionType::integer,
              "1",
              "with --target: each clip is the best of this many drawn (the one whose own arrival is nearest the target)",
              {},
              1,
              1024},
             {"facing",
              OptionType::number,
              "0",
              "with --path: the body faces this many degrees to the left of the direction of travel (90: strafing right)",
              {},
              -180,
              180}}}) {}

  std::vector<Clip> synthesize(const SynthesisRequest& request) const override {
    const bool follow = request.options.has("path") && !request.options.get("path").empty();
    if (request.target || follow) return steered(request, follow);
    const Model model = model_from(request.options, default_model(request.options, false));
    const int action = asks_action(request.options) ? action_index(model, request.options.get("action")) : -1;
    const std::vector<int> start_pool = action >= 0 ? starts_of_action(model, action) : std::vector<int>{};
    if (action >= 0 && start_pool.empty() && !request.prime)
      throw Error(ErrorCode::usage, "the model keeps no start of the action '" + model.actions[static_cast<std::size_t>(action)] +
                                        "' to begin from: give --prime");
    // A model with actions reads the asked one at every frame; unasked, a clip continues the
    // action of the start it begins from (a primed one reads none).
    FrameFeed feed;
    if (!model.actions.empty())
      feed = [&](int sequence, int, float* row) {
        const int a =
            action >= 0 || request.prime ? action : model.start_actions[static_cast<std::size_t>(start_of(model, request.seed, sequence))];
        write_action(model, a, row);
      };
    DecodeOptions decode{.smooth_hz = smoothing(request.options, model), .ground = request.options.get_bool("ground")};
    decode.trunk_smooth_hz = trunk_smoothing(request.options, model);
    decode.use_contacts = request.options.get_bool("planted");
    const int dims = model.config.dims.x;
    // Priming: the clip on the rig, its last frames read by the model, the output placed
    // where the clip is (its own world), continuing from its last frame.
    std::vector<double> prime_rows, read;  // decoded before the generated frames; read by the model
    int prime_frames = 0, kept = 0;
    BodyFrame first = start_frame();
    if (request.prime) {
      if (!request.registry) throw Error(ErrorCode::internal, "priming needs the registry");
      const RigMotion rig = to_rig(*request.prime, request.options.get("map"));
      const int n = rig.frames();
      if (n < 2) throw Error(ErrorCode::bad_input, "a clip to continue needs at least 2 frames", SourceLocation{rig.source, 0, 0});
      const std::vector<double> all = features_of(model, rig);
      prime_frames = std::min<int>(n, static_cast<int>(request.options.get_int("prime_frames")));
      read.assign(all.end() - static_cast<std::ptrdiff_t>(prime_frames) * dims, all.end());
      with_action(model, action, read);
      // Without the clip in the output, decode from its last frame (the continuation's
      // velocities are relative to it) and drop that frame afterwards.
      kept = request.options.get_bool("keep_prime") ? n : 1;
      prime_rows.assign(all.end() - static_cast<std::ptrdiff_t>(kept) * dims, all.end());
      first = body_frames(rig)[static_cast<std::size_t>(n - kept)];
    }
    const int threads = threads_of(request.options);
    // What a part of the run holds while it is made (measured: 4.7 KB per frame of one
    // clip, 90 KB per 16-frame clip with its file), against the budget, before any of it.
    const int part = request.emit ? std::min(request.count, clips_per_part) : request.count;
    const double needed = static_cast<double>(part) * (static_cast<double>(request.frames + kept) * 5000.0 + 30000.0);
    const double budget = memory_budget_of(request.options);
    if (needed > budget) {
      char text[256];
      std::snprintf(text, sizeof text, "%d clips of %d frames need about %.0f MB at once, over the memory budget of %.0f MB", part,
                    request.frames, std::ceil(needed / 1e6), budget / 1e6);
      throw Error(ErrorCode::usage, std::string(text) + "; raise it with --max-memory MB (or ask for fewer frames)");
    }
    std::vector<Clip> clips;
    double worst = 0, mean = 0;
    for (int part_first = 0; part_first < request.count; part_first += part) {
      const int part_count = std::min(part, request.count - part_first);
      const Eigen::MatrixXd features =
          generate_features(model, part_count, request.frames, request.seed, read, request.prime ? prime_frames : 0,
                            temperature_of(request.options, model), threads, part_first, latent_correlation_of(request.options, model),
                            feed, start_pool, action >= 0 ? action_guidance_of(request.options, model) : 0.0);
      std::vector<Decoded> decoded = decode_sequences(model, features, request.frames, first, decode, threads, prime_rows);
      for (int k = 0; k < part_count; ++k) {
        const int i = part_first + k;
        Decoded& d = decoded[static_cast<std::size_t>(k)];
        const int total = d.clip.motion.frame_count();
        if (request.prime && kept == 1) d.clip.motion = d.clip.motion.slice(1, total);
        Clip& clip = d.clip;
        clip.metadata.properties.push_back({"vrnn seed", std::to_string(request.seed)});
        clip.metadata.properties.push_back({"vrnn sequence", std::to_string(i)});
        if (!request.prime && model.start_count() > 0)
          clip.metadata.properties.push_back({"vrnn start", std::to_string(start_of(model, request.seed, i, start_pool))});
        if (action >= 0) clip.metadata.properties.push_back({"vrnn action", model.actions[static_cast<std::size_t>(action)]});
        if (model.kind == FeatureKind::positions) {
          clip.metadata.properties.push_back({"pose fit mean error (m)", std::to_string(d.fit_mean)});
          clip.metadata.properties.push_back({"pose fit max error (m)", std::to_string(d.fit_max)});
        }
        worst = std::max(worst, d.fit_max);
        mean += d.fit_mean / request.count;
        if (request.emit)
          request.emit(std::move(clip));
        else
          clips.push_back(std::move(clip));
      }
    }
    if (model.kind == FeatureKind::positions) {
      char text[160];
      std::snprintf(text, sizeof text, "pose fit to the rig skeleton: mean joint error %.1f mm, max %.1f mm", mean * 1000, worst * 1000);
      request.diagnostics.note(text);
    }
    return clips;
  }

  std::vector<TaskInfo> tasks() const override {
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
          {"batch",
           OptionType::integer,
           "",
           "windows per batch, capped at the training set (" + preset_note("batch") + ")",
           {},
           1,
           10000000},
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
           "parameters kept: best (epoch on validation) or last (scheduled sampling raises the teacher-forced loss; " +
               preset_note("keep") + ")",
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
          {"starts",
           OptionType::integer,
           "128",
           "snippets of training frames stored for generation to start from (0: none)",
           {},
           0,
           100000},
          {"start_frames", OptionType::integer, "8", "frames per start snippet", {}, 1, 100000},
          {"window", OptionType::integer, "", "window length, frames (" + preset_note("window") + ")", {}, 2, 100000},
          {"hop", OptionType::integer, "", "hop between windows, frames (" + preset_note("hop") + ")", {}, 1, 100000}},
         &train_task},
        {"eval",
         "evaluate a model on data: test-split losses, and the BVH files mtk synth writes against held-out clips converted to BVH",
         {model_option,
          map_option,
          rates_option,
          threads_option,
          smooth_option,
          smooth_trunk_option,
          temperature_option,
          latent_correlation_option,
          ground_option,
          planted_option,
          {"candidates", OptionType::integer, "", "--task inbetween: as mtk synth vrnn --candidates"},
          {.name = "guidance",
           .type = OptionType::number,
           .help = "--task action: as mtk synth vrnn --guidance",
           .minimum = 0,
           .maximum = 20},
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
           {"motion", "inbetween", "path", "action"}}},
         &eval_task},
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
          {"sizes", OptionType::string, "48,32,8,32,32",
           "layer sizes f1,f2,z,h,psi (the paper's; the bundled cmu model: 128,64,16,128,64)"},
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

 private:
  // In-betweening (--prime and --target) or path following (--path).
  std::vector<Clip> steered(const SynthesisRequest& request, bool follow) const {
    const Options& o = request.options;
    const Model model = model_from(o, default_model(o, true));
    require_controls(model, follow ? "--path" : "--target");
    GenerationSettings settings;
    settings.seed = request.seed, settings.count = request.count, settings.threads = threads_of(o);
    settings.temperature = temperature_of(o, model), settings.latent_correlation = latent_correlation_of(o, model);
    settings.decode = DecodeOptions{.smooth_hz = smoothing(o, model), .ground = o.get_bool("ground")};
    settings.decode.trunk_smooth_hz = trunk_smoothing(o, model);
    settings.decode.use_contacts = o.get_bool("planted");
    settings.candidates = static_cast<int>(o.get_int("candidates"));
    settings.action = asks_action(o) ? action_index(model, o.get("action")) : -1;
    settings.action_guidance = action_guidance_of(o, model);
    if (follow && settings.action >= 0 && starts_of_action(model, settings.action).empty())
      throw Error(ErrorCode::usage, "the model keeps no start of the action '" + o.get("action") + "' to begin the path from");
    const double needed = static_cast<double>(request.count) * (static_cast<double>(request.frames + 64) * 5000.0 + 30000.0);
    if (needed > memory_budget_of(o))
      throw Error(ErrorCode::usage, std::to_string(request.count) + " clips of " + std::to_string(request.frames) +
                                        " frames are over the memory budget; raise it with --max-memory MB (or ask for fewer)");
    std::vector<Clip> clips;
    if (follow) {
      if (request.prime || request.target)
        throw Error(ErrorCode::usage, "--path starts where its first row is: it takes no --prime or --target");
      const GroundPath path = read_path(o.get("path"));
      constexpr double pi = 3.14159265358979323846;
      clips = follow_path(model, path_frames(path, request.frames + path_frames_beyond, o.get_number("facing") * pi / 180), request.frames,
                          settings);
    } else {
      if (!request.prime) throw Error(ErrorCode::usage, "--target needs --prime: the motion the transition starts from");
      const Skeleton &a = request.prime->skeleton, &b = request.target->skeleton;
      bool same = a.size() == b.size();
      for (int j = 0; same && j < a.size(); ++j) same = a[j].name == b[j].name && a[j].parent == b[j].parent;
      if (!same)
        throw Error(ErrorCode::bad_input,
                    "the target is on another skeleton than the clip it continues (" + std::to_string(b.size()) + " joints against " +
                        std::to_string(a.size()) + ", or other names): give a target cut from the same rig",
                    SourceLocation{request.target->metadata.source_path, 0, 0});
      const RigMotion past = to_rig(*request.prime, o.get("map")), target = to_rig(*request.target, o.get("map"));
      clips =
          inbetween(model, past, target, request.frames, static_cast<int>(o.get_int("prime_frames")), o.get_bool("keep_prime"), settings);
    }
    for (std::size_t i = 0; i < clips.size(); ++i) {
      clips[i].metadata.properties.push_back({"vrnn seed", std::to_string(request.seed)});
      clips[i].metadata.properties.push_back({"vrnn sequence", std::to_string(i)});
      clips[i].metadata.properties.push_back({"vrnn steering", follow ? "path " + o.get("path") : "in-between"});
      if (settings.action >= 0) clips[i].metadata.properties.push_back({"vrnn action", o.get("action")});
    }
    return clips;
  }

  static void train_task(const TaskRequest& r) {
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
      t.actions = label_clips(data, table, minimum_action_windows);
      if (t.actions.empty())
        throw Error(ErrorCode::bad_input,
                    "no action has " + std::to_string(minimum_action_windows) + " training windows among the labelled clips",
                    SourceLocation{table.source.string(), 0, 0});
      action_record = {{"labels", table.source.filename().string()}, {"actions", t.actions}};
      for (std::size_t a = 0; a < t.actions.size(); ++a) {
        int clip_count = 0, windows = 0;
        for (const auto& c : data.clips) clip_count += c.action == static_cast<int>(a) && !c.mirrored;
        for (const auto& w : data.train) windows += data.clips[static_cast<std::size_t>(w.clip)].action == static_cast<int>(a);
        action_record["clips"][t.actions[a]] = clip_count;
        action_record["train_windows"][t.actions[a]] = windows;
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
  }

  static void eval_task(const TaskRequest& r) {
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
      for (const char* key :
           {"model", "smooth", "smooth_trunk", "temperature", "latent_correlation", "ground", "planted", "map", "candidates", "guidance"})
        if (r.options.has(key)) s.synthesis_options[key] = r.options.get(key);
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
      return;
    }
    EvaluationOptions e;
    e.registry = &r.registry;
    e.synthesizer = &r.registry.synthesizer("vrnn");
    e.diagnostics = &r.diagnostics;
    // What `mtk synth vrnn` would be given: the same model and generation settings.
    for (const char* key : {"model", "smooth", "smooth_trunk", "temperature", "latent_correlation", "ground", "planted"})
      if (r.options.has(key)) e.synthesis_options[key] = r.options.get(key);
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
  }

  static void features_task(const TaskRequest& r) {
    const std::vector<InputFile> files = expand_inputs(r.registry, r.input);
    if (files.size() != 1 || r.output.empty()) throw Error(ErrorCode::usage, "features: one input clip and -o OUT.csv|OUT.npy");
    Clip clip = read_input(r.registry, r.input, files[0].path, r.diagnostics);
    const RigMotion rig = to_rig(std::move(clip), r.options.get("map"));
    if (rig.frames() == 0) throw Error(ErrorCode::bad_input, "the clip has no frames", SourceLocation{files[0].path.string(), 0, 0});
    write_features(compute_features(rig), rig.frames(), r.output);
  }

  static void plot_task(const TaskRequest& r) {
    if (r.input.paths.size() != 1 || r.output.empty()) throw Error(ErrorCode::usage, "plot: one training log and -o OUT.png|svg|pdf");
    const std::string size = r.options.get("size");
    int width = 0, height = 0;
    char tail = 0;
    if (std::sscanf(size.c_str(), "%dx%d%c", &width, &height, &tail) != 2 || width < 200 || height < 150 || width > 10000 || height > 10000)
      throw Error(ErrorCode::usage, "size must be WxH between 200x150 and 10000x10000 (got '" + size + "')");
    plot_training_log(r.input.paths[0], r.output, width, height);
  }

  static void bench_train(const TaskRequest& r) {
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
  }

  // The past and the target are the model's own motion (a free generation on the rig), so
  // the benchmark needs no data; the path is a 10 s line at 1.3 m/s.
  static void bench_steer(const TaskRequest& r) {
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
  }

  static void bench_generate(const TaskRequest& r) {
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
  }
};

}  // namespace

}  // namespace mtk::vrnn

MTK_PLUGIN(vrnn, "1.0.0") { registry.add(std::make_shared<mtk::vrnn::VrnnSynthesizer>()); }
