#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/plugin.hpp>

namespace mtk {

struct ExportContext {
  OutputSink& sink;
  const Options& options;
  Diagnostics& diagnostics;
};

// Writes one clip. The registry validates the clip first; the sink makes the write atomic.
class Exporter : public Plugin {
 public:
  using Plugin::Plugin;
  PluginKind kind() const final { return PluginKind::exporter; }
  virtual void write(const Clip& clip, const ExportContext& context) const = 0;
};

}  // namespace mtk
