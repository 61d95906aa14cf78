#pragma once
// The VRNN's tasks for `mtk train|eval|features|plot|bench vrnn...`: training, the
// evaluations, the paper's features, training curves and the benchmarks, each with its
// options and handler.

#include <mtk/plugin/registry.hpp>

#include <vector>

namespace mtk::vrnn {

std::vector<TaskInfo> vrnn_tasks();

}  // namespace mtk::vrnn
