#pragma once
// Shared state of the mtk command line: the registry and how to report to the user.
// Each subcommand lives in its own file and talks to plugins only through the registry.

#include "timings.hpp"

#include <mtk/plugin/input.hpp>

#include <CLI/CLI.hpp>

#include <functional>
#include <iostream>
#include <string>
#include <vector>

namespace mtk::cli {

class StderrDiagnostics : public Diagnostics {
 public:
  explicit StderrDiagnostics(const bool& quiet) : quiet_(quiet) {}
  void warning(const std::string& message) override;
  void note(const std::string& message) override;

 private:
  const bool& quiet_;
};

struct Context {
  Registry registry;
  std::vector<std::string> plugin_paths;
  bool quiet = false;
  StderrDiagnostics diagnostics{quiet};
  Timings timings;  // --timings; commands lap their phases into it
};

// A subcommand: its CLI11 parser and what runs when it is chosen (returns the exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_convert(CLI::App& parent, Context& context);
Command add_filter(CLI::App& parent, Context& context);
Command add_info(CLI::App& parent, Context& context);
Command add_plugins(CLI::App& parent, Context& context);
Command add_bench(CLI::App& parent, Context& context);
Command add_synth(CLI::App& parent, Context& context);
Command add_train(CLI::App& parent, Context& context);
Command add_eval(CLI::App& parent, Context& context);
Command add_features(CLI::App& parent, Context& context);
Command add_render(CLI::App& parent, Context& context);
Command add_plot(CLI::App& parent, Context& context);
Command add_view(CLI::App& parent, Context& context);

// The input flags every command that reads motion takes, the same everywhere: --from,
// --skeleton and --opt (importer options; with an exporter, in.KEY / out.KEY pick a side).
// The command adds its positional paths to spec.paths itself.
void add_input_options(CLI::App& app, InputSpec& spec, const std::string& opt_help = "importer option KEY=VALUE; repeatable");

// Every file the spec names; Error(usage) when `one` and it names more than one.
std::vector<InputFile> input_files(const Context& context, const InputSpec& spec, bool one = false);

}  // namespace mtk::cli
