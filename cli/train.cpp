// mtk train NAME ...: trains a synthesizer's model (its "train" task).
#include "tasks.hpp"

namespace mtk::cli {

Command add_train(CLI::App& parent, Context& context) {
  CLI::App* app = parent.add_subcommand("train", "train a synthesizer's model: mtk train vrnn --data DIR -o MODEL (mtk train vrnn --help)");
  auto name = std::make_shared<std::string>();
  app->add_option("synthesizer", *name, "synthesizer to train (e.g. vrnn)")->required();
  app->prefix_command();
  app->set_help_flag();
  return {app, [&context, name, app] { return run_synthesizer_task(context, *name, "train", app->remaining()); }};
}

}  // namespace mtk::cli
