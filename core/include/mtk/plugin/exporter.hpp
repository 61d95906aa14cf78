#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/plugin.hpp>

#include <vector>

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
  // Exporters that put several clips into one file (a grid of previews) say so and take
  // them all at once; the others get one clip per file.
  virtual bool writes_many() const { return false; }
  virtual void write_many(const std::vector<const Clip*>& clips, const ExportContext& context) const {
    for (const Clip* clip : clips) write(*clip, context);
  }
};

}  // namespace mtk
