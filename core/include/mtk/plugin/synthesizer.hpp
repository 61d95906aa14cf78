#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/plugin.hpp>

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace mtk {

class Registry;

struct SynthesisRequest {
  int frames = 128;
  int count = 1;
  std::uint64_t seed = 0;
  const Options& options;
  Diagnostics& diagnostics;
  const Registry* registry = nullptr;  // to bring `prime` to the synthesizer's skeleton
  const Clip* prime = nullptr;         // motion to continue (mtk synth --prime), or none
};

// A job a synthesizer offers besides synthesis: a trainable model trains, evaluates and
// benchmarks itself through these, so the command line needs no knowledge of the model.
struct TaskInfo {
  std::string name;         // "train", "eval", "bench-train", ...
  std::string description;  // one line
  std::vector<OptionSpec> options;
};

struct TaskRequest {
  const Registry& registry;                   // to read data through the importers and filters
  std::vector<std::filesystem::path> inputs;  // data files or folders (--data)
  std::filesystem::path output;               // -o, empty if not given
  const Options& options;                     // checked against the task's options
  Diagnostics& diagnostics;
  std::ostream& out;       // results (JSON lines, reports)
  std::ostream& progress;  // progress lines (a terminal, usually)
};

// Makes new clips (a generative model, a procedural generator...).
class Synthesizer : public Plugin {
 public:
  using Plugin::Plugin;
  PluginKind kind() const final { return PluginKind::synthesizer; }
  virtual std::vector<Clip> synthesize(const SynthesisRequest& request) const = 0;
  virtual std::vector<TaskInfo> tasks() const { return {}; }
  // Runs one of tasks(); Registry::run_task checks the name and the options first.
  virtual void run_task(const std::string& /*task*/, const TaskRequest& /*request*/) const {}
};

}  // namespace mtk
