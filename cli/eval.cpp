// mtk eval NAME ...: evaluates a synthesizer's model on data (its "eval" task).
#include "tasks.hpp"

namespace mtk::cli {

Command add_eval(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("eval", "evaluate a model: mtk eval vrnn --model FILE --data DIR [--json] (mtk eval vrnn --help)");
  auto name = std::make_shared<std::string>();
  app->add_option("synthesizer", *name, "synthesizer whose model to evaluate (e.g. vrnn)")->required();
  app->prefix_command();
  app->set_help_flag();
  return {app, [&context, name, app] { return run_synthesizer_task(context, *name, "eval", app->remaining()); }};
}

}  // namespace mtk::cli
