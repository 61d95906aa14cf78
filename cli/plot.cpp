// mtk plot LOG.csv -o OUT.png|svg|pdf: training curves from a model's training log (the
// "plot" task of a synthesizer, vrnn by default).
#include "tasks.hpp"

namespace mtk::cli {

namespace {
struct PlotSettings {
  std::string log, output, model = "vrnn", size;
};
}  // namespace

Command add_plot(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("plot", "plot a training log (loss, reconstruction, KL, validation against epoch)");
  auto s = std::make_shared<PlotSettings>();
  app->add_option("log", s->log, "training log CSV (mtk train writes MODEL.csv)")->required();
  app->add_option("-o,--output", s->output, "OUT.png, OUT.svg or OUT.pdf")->required();
  app->add_option("--size", s->size, "picture size in pixels (default 900x600)")->type_name("WxH");
  app->add_option("--model", s->model, "synthesizer whose log it is")->capture_default_str();
  return {app, [&context, s] {
            OptionValues options;
            if (!s->size.empty()) options["size"] = s->size;
            InputSpec log;
            log.paths = {s->log};
            return run_task(context, s->model, "plot", log, s->output, options);
          }};
}

}  // namespace mtk::cli
