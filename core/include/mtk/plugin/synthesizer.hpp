#pragma once
#include <mtk/clip.hpp>
#include <mtk/io.hpp>
#include <mtk/plugin/input_spec.hpp>
#include <mtk/plugin/plugin.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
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
  const Clip* target = nullptr;        // motion to arrive at after `prime` (mtk synth --target), or none
  // When set, the synthesizer may hand over each clip here, in order, as soon as it is
  // made, and return none: what is written need not be held (100,000 clips took 3.9 GB).
  std::function<void(Clip&&)> emit;
};

// What a task reports besides its printed lines, for front ends that are not a terminal:
// Python reads these, never the text. Both are optional for a task to call.
class TaskObserver {
 public:
  virtual ~TaskObserver() = default;
  // `done` of `total` steps of `stage` ("epoch"), with the one-line summary it prints.
  virtual void progress(std::string_view stage, long done, long total, std::string_view summary) {
    (void)stage, (void)done, (void)total, (void)summary;
  }
  // The task's result, a JSON object (what `--json` prints, or what a task that prints no
  // JSON found: a trained model's path and losses).
  virtual void result(std::string_view json) { (void)json; }
};

struct TaskRequest {
  const Registry& registry;      // to read data through the importers and filters
  InputSpec input;               // the data (--data, repeatable), read with read_input()
  std::filesystem::path output;  // -o, empty if not given
  const Options& options;        // checked against the task's options
  Diagnostics& diagnostics;
  std::ostream& out;                 // results (JSON lines, reports)
  std::ostream& progress;            // progress lines (a terminal, usually)
  TaskObserver* observer = nullptr;  // structured progress and result, when a front end asks
};

// A job a synthesizer offers besides synthesis: a trainable model trains, evaluates and
// benchmarks itself through these, so the command line needs no knowledge of the model.
// The command line builds each task's flags and help from `options`; Registry::run_task
// checks the name and the options, then calls `run`.
struct TaskInfo {
  std::string name;         // "train", "eval", "bench-train", ...
  std::string description;  // one line
  std::vector<OptionSpec> options;
  std::function<void(const TaskRequest&)> run;
};

// Makes new clips (a generative model, a procedural generator...).
class Synthesizer : public Plugin {
 public:
  using Plugin::Plugin;
  PluginKind kind() const final { return PluginKind::synthesizer; }
  virtual std::vector<Clip> synthesize(const SynthesisRequest& request) const = 0;
  virtual std::vector<TaskInfo> tasks() const { return {}; }
};

}  // namespace mtk
