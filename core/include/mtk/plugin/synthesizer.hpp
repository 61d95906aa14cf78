#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/plugin.hpp>

#include <cstdint>
#include <vector>

namespace mtk {

struct SynthesisRequest {
  int frames = 128;
  int count = 1;
  std::uint64_t seed = 0;
  const Options& options;
  Diagnostics& diagnostics;
};

// Makes new clips (a generative model, a procedural generator...).
class Synthesizer : public Plugin {
 public:
  using Plugin::Plugin;
  PluginKind kind() const final { return PluginKind::synthesizer; }
  virtual std::vector<Clip> synthesize(const SynthesisRequest& request) const = 0;
};

}  // namespace mtk
