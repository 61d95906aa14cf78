#pragma once
// Shared state of the mtk command line: the registry and how to report to the user.
// Each subcommand lives in its own file and talks to plugins only through the registry.

#include <mtk/plugin/registry.hpp>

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

// True if the plugin (may be null) declares option `key`.
bool declares(const Plugin* plugin, const std::string& key);

// Splits --opt values between an importer and an exporter: a bare KEY goes to whichever
// declares it (both if both do); "in.KEY" and "out.KEY" pick one. Unknown keys are a usage
// error listing what each side accepts.
// With `registry`, a key that only a filter takes says how to give it to the filter.
void route_options(const std::vector<std::string>& assignments, const Plugin* importer, const Plugin* exporter,
                   OptionValues& importer_options, OptionValues& exporter_options, const Registry* registry = nullptr);

// Adds --skeleton to an importer's options if it takes one.
void add_skeleton_option(const std::string& skeleton, const Importer& importer, OptionValues& importer_options);

}  // namespace mtk::cli
