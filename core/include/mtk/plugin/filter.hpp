#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/plugin.hpp>

namespace mtk {

class Registry;

struct FilterContext {
  const Options& options;
  Diagnostics& diagnostics;
  // The registry running the filter, for filters that read another file (retarget's
  // to=CHARACTER); null outside one.
  const Registry* registry = nullptr;
};

// Turns a clip into another clip (resampling, smoothing, retargeting...).
class Filter : public Plugin {
 public:
  using Plugin::Plugin;
  PluginKind kind() const final { return PluginKind::filter; }
  virtual Clip apply(Clip clip, const FilterContext& context) const = 0;
};

}  // namespace mtk
