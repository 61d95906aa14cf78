// mtk eval NAME ...: evaluates a synthesizer's model on data (its "eval" task).
#include "tasks.hpp"

namespace mtk::cli {

Command add_eval(CLI::App& parent, Context& context) {
  return add_task_verb(parent, context, "eval", "evaluate a model: mtk eval vrnn --model FILE --data DIR [--json] (mtk eval vrnn --help)");
}

}  // namespace mtk::cli
