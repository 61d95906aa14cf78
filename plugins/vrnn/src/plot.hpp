#pragma once
// Training curves from the CSV log `mtk train` writes: loss, reconstruction and validation
// loss against epoch (log scale) above, the KL term below. PNG, SVG or PDF by extension.

#include <filesystem>

namespace mtk::vrnn {

void plot_training_log(const std::filesystem::path& log, const std::filesystem::path& output, int width, int height);

}  // namespace mtk::vrnn
