#pragma once
// What every plugin has: a name, a description, the file extensions it handles (formats
// only) and the options it accepts.

#include <mtk/error.hpp>
#include <mtk/options.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace mtk {

enum class PluginKind { importer, exporter, filter, synthesizer };
const char* to_string(PluginKind kind);

struct PluginInfo {
  std::string name;                     // lookup key: "bvh", "amc", "resample", "vrnn"
  std::string description;              // one line for `mtk plugins`
  std::vector<std::string> extensions;  // lower case, without the dot
  std::vector<OptionSpec> options;
  // False for importers of skeleton-only files (ASF): directory conversion skips them.
  bool has_motion = true;
  // What the plugin handles beyond a skeleton's motion, asked with Plugin::supports():
  //   "markers"  a filter keeps a clip's markers in step (and works on a clip of markers
  //              alone); an exporter writes them.
  std::vector<std::string> features;
};

class Plugin {
 public:
  explicit Plugin(PluginInfo info) : info_(std::move(info)) {}
  virtual ~Plugin() = default;
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;

  const PluginInfo& info() const { return info_; }
  virtual PluginKind kind() const = 0;
  bool supports(std::string_view feature) const {
    for (const std::string& f : info_.features)
      if (f == feature) return true;
    return false;
  }

 private:
  PluginInfo info_;
};

}  // namespace mtk
