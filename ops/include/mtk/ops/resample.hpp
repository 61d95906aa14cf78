#pragma once
// Changing a clip's frame rate: rotations slerped, translations linear, frames that fall on
// input frames copied exactly.

#include <mtk/clip.hpp>

namespace mtk {

// `max_memory_mb`: what the resampled motion may take (0: motion_budget_bytes' default);
// `budget_hint` is how the message tells the user to raise it. Throws Error(usage) for a
// rate that is not positive or would make more frames than that.
Clip resample(Clip clip, double fps, double max_memory_mb = 0, const std::string& budget_hint = "resample:max_memory=MB");

}  // namespace mtk
