#pragma once
// `mtk synth vrnn`: its options, and the clips it makes: free or primed generation, an
// asked action, in-betweening (--prime --target) and path following (--path).

#include <mtk/clip.hpp>
#include <mtk/plugin/registry.hpp>

#include <vector>

namespace mtk::vrnn {

std::vector<OptionSpec> synthesis_options();
std::vector<Clip> synthesize_clips(const SynthesisRequest& request);

}  // namespace mtk::vrnn
