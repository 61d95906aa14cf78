#include "settings.hpp"

#include "actions.hpp"
#include "steer.hpp"

#include <mtk/ops/retarget.hpp>
#include <mtk/threads.hpp>

#include <algorithm>
#include <charconv>

namespace mtk::vrnn {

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

const std::vector<OptionSpec>& generation_options() {
  static const std::vector<OptionSpec> options = {smooth_option, smooth_trunk_option, temperature_option, latent_correlation_option,
                                                  ground_option, planted_option};
  return options;
}

int threads_of(const Options& options) {
  const int n = static_cast<int>(options.get_int("threads"));
  return n > 0 ? n : static_cast<int>(std::min(thread_budget(), 1024u));
}

// `fallback`: the bundled model a request without --model gets (steer for steering, action
// for an action).
Model model_from(const Options& options, const char* fallback) {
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

int positive(const Options& o, const std::string& key, long long max) {
  const long long v = o.get_int(key);
  if (v < 1 || v > max)
    throw Error(ErrorCode::usage, "--" + key + " must be between 1 and " + std::to_string(max) + " (got " + std::to_string(v) + ")");
  return static_cast<int>(v);
}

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
namespace {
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
}  // namespace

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

}  // namespace mtk::vrnn
