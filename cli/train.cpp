// mtk train NAME ...: trains a synthesizer's model (its "train" task).
#include "tasks.hpp"

namespace mtk::cli {

Command add_train(CLI::App& parent, Context& context) {
  return add_task_verb(parent, context, "train", "train a synthesizer's model: mtk train vrnn --data DIR -o MODEL (mtk train vrnn --help)");
}

}  // namespace mtk::cli
