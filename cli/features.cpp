// mtk features IN -o OUT.csv|OUT.npy: a model's per-frame features of a clip, through the
// same code as its training (the "features" task of a synthesizer, vrnn by default).
#include "tasks.hpp"

namespace mtk::cli {

namespace {
struct FeaturesSettings {
  std::string input, output, map, model = "vrnn";
};
}  // namespace

Command add_features(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("features", "per-frame model features of a clip (CSV or NumPy .npy)");
  auto s = std::make_shared<FeaturesSettings>();
  app->add_option("input", s->input, "motion file")->required();
  app->add_option("-o,--output", s->output, "OUT.csv or OUT.npy")->required();
  app->add_option("--map", s->map, "joint map: a retarget preset or a map file (default: auto)")->type_name("PRESET|FILE");
  app->add_option("--model", s->model, "synthesizer whose features to compute")->capture_default_str();
  return {app, [&context, s] {
            std::vector<std::string> args = {"--data", s->input, "-o", s->output};
            if (!s->map.empty()) args.insert(args.end(), {"--map", s->map});
            return run_synthesizer_task(context, s->model, "features", args);
          }};
}

}  // namespace mtk::cli
