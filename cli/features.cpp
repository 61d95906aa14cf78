// mtk features IN -o OUT.csv|OUT.npy: a model's per-frame features of a clip, through the
// same code as its training (the "features" task of a synthesizer, vrnn by default).
#include "tasks.hpp"

namespace mtk::cli {

namespace {
struct FeaturesSettings {
  InputSpec input;
  std::string output, map, model = "vrnn";
};
}  // namespace

Command add_features(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("features", "per-frame model features of a clip (CSV or NumPy .npy)");
  auto s = std::make_shared<FeaturesSettings>();
  app->add_option("input", s->input.paths, "motion file")->required()->expected(1);
  app->add_option("-o,--output", s->output, "OUT.csv or OUT.npy")->required();
  add_input_options(*app, s->input);
  app->add_option("--map", s->map, "joint map: a retarget preset or a map file (default: auto)")->type_name("PRESET|FILE");
  app->add_option("--model", s->model, "synthesizer whose features to compute")->capture_default_str();
  return {app, [&context, s] {
            OptionValues options;
            if (!s->map.empty()) options["map"] = s->map;
            return run_task(context, s->model, "features", s->input, s->output, options);
          }};
}

}  // namespace mtk::cli
