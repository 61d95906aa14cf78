#pragma once
// What a VRNN request says: the option specs that synth and its tasks share, the settings
// read from them (an option when given, else the model's recorded value), and the table of
// what `mtk train vrnn` takes under each preset.

#include "model_file.hpp"
#include "rig.hpp"

#include <mtk/options.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace mtk::vrnn {

extern const OptionSpec model_option, map_option, threads_option, rates_option, smooth_option, temperature_option, smooth_trunk_option,
    latent_correlation_option, generation_threads_option, ground_option, max_memory_spec, planted_option;

// How generated motion is made and cleaned up (smooth, smooth_trunk, temperature,
// latent_correlation, ground, planted): synth's options, which eval takes too, to measure
// what synth makes.
const std::vector<OptionSpec>& generation_options();

// The `threads` option, 0 meaning the thread budget.
int threads_of(const Options& options);
// The --model named, else the bundled `fallback` (default_model's).
Model model_from(const Options& options, const char* fallback = "cmu");
bool asks_action(const Options& options);
// The bundled model a request without --model gets: action for --action, steer for
// steering (`steered`), else cmu.
const char* default_model(const Options& options, bool steered);
// A generation setting: the option when given, else the model's recorded value, else `fallback`.
double setting(const Options& options, const char* option, const Model& model, const char* record_key, double fallback);
double smoothing(const Options& options, const Model& model);  // the model's recommended cutoff unless one is given
double trunk_smoothing(const Options& options, const Model& model);
double temperature_of(const Options& options, const Model& model);
double action_guidance_of(const Options& options, const Model& model);
double latent_correlation_of(const Options& options, const Model& model);
double memory_budget_of(const Options& options);  // bytes
// An integer option in [1, max]; throws Error(usage) naming it otherwise.
int positive(const Options& o, const std::string& key, long long max = 1 << 24);

// A clip's features of the model's kind, on the rig (a model with steering or action
// columns reads them as zeros: nothing asked).
std::vector<double> features_of(const Model& model, const RigMotion& rig);

// What an option of `mtk train vrnn` left out takes under each preset: one table, which
// the help strings quote and the training task reads, so the two cannot disagree.
struct PresetDefault {
  std::string_view key, cmu, paper;
};
const PresetDefault& preset_default(std::string_view key);
// "preset cmu: 200, paper: 2000", for a help string.
std::string preset_note(std::string_view key);
double parse_double(std::string_view text);
// The text of an option as given, else the preset's default.
std::string preset_text(const Options& options, const std::string& key, bool paper);

}  // namespace mtk::vrnn
