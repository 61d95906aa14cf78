// The VRNN synthesizer of Murakami and Ikuzawa: `mtk synth vrnn` (synthesis.hpp), and its
// tasks (tasks.hpp: train, eval, features, plot, bench-train, bench-generate, bench-steer)
// for `mtk train|eval|features|plot|bench`.
#include "synthesis.hpp"
#include "tasks.hpp"

namespace mtk::vrnn {

namespace {

class VrnnSynthesizer : public Synthesizer {
 public:
  VrnnSynthesizer()
      : Synthesizer(PluginInfo{"vrnn",
                               "human motion VRNN (Murakami and Ikuzawa), trained on CMU mocap; tasks: train, eval, features, plot, "
                               "bench-train, bench-generate",
                               {},
                               synthesis_options()}) {}

  std::vector<Clip> synthesize(const SynthesisRequest& request) const override { return synthesize_clips(request); }
  std::vector<TaskInfo> tasks() const override { return vrnn_tasks(); }
};

}  // namespace

}  // namespace mtk::vrnn

MTK_PLUGIN(vrnn, "1.0.0") { registry.add(std::make_shared<mtk::vrnn::VrnnSynthesizer>()); }
