#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/plugin.hpp>

#include <string_view>

namespace mtk {

struct ImportContext {
  const InputSource& source;
  const Options& options;
  Diagnostics& diagnostics;
};

// Reads one file into a clip. Implementations are stateless (const) so the command line can
// import many files on several threads with one instance.
class Importer : public Plugin {
 public:
  using Plugin::Plugin;
  PluginKind kind() const final { return PluginKind::importer; }

  // Content sniffing for files whose extension says nothing: true if `head` (the first
  // bytes of the file) looks like this format.
  virtual bool can_read(std::string_view head) const {
    (void)head;
    return false;
  }

  // Throws Error with the file (and line) on bad input. The registry validates the result.
  virtual Clip read(const ImportContext& context) const = 0;
};

}  // namespace mtk
