#pragma once
// Flags built from plugin option specs, so a synthesizer's options and each of its tasks'
// options are command-line flags with help in the one CLI11 style: `--kl-weight 0.5` (or
// --kl_weight), `--json` alone for a boolean, `--json=false`. And the commands that run a
// synthesizer's tasks (train, eval, bench NAME-TASK): one subcommand per synthesizer that
// offers the task, built from the registry before the command line is parsed.

#include "cli.hpp"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mtk::cli {

class SpecFlags {
 public:
  // Adds a flag per spec; a spec named like a flag the app has already is left to that flag.
  void add(CLI::App& app, const std::vector<OptionSpec>& specs);
  // The flags given on the command line, by option key.
  void collect(OptionValues& into) const;

 private:
  std::map<std::string, std::string> values_;  // node-stable: CLI11 writes into them
  std::vector<std::pair<std::string, const CLI::Option*>> flags_;
};

// `mtk VERB NAME [--data PATH]... [-o OUT] [task flags]` for every synthesizer with `task`.
// `name_of` gives the subcommand's name for a synthesizer (e.g. "vrnn-train" under bench).
struct TaskCommand {
  std::string synthesizer;
  std::string task;
  CLI::App* app = nullptr;
  std::shared_ptr<InputSpec> input = std::make_shared<InputSpec>();
  std::shared_ptr<std::string> output = std::make_shared<std::string>();
  std::shared_ptr<SpecFlags> flags = std::make_shared<SpecFlags>();
};
std::vector<TaskCommand> add_task_commands(CLI::App& parent, Context& context, const std::string& task_prefix, bool bench_names);

// `mtk VERB`, whose subcommands are the synthesizers offering task VERB (train, eval).
Command add_task_verb(CLI::App& parent, Context& context, const std::string& verb, const std::string& description);

// Runs the task of the subcommand that was parsed; -1 if none was.
int run_parsed_task(Context& context, const std::vector<TaskCommand>& commands);

// Runs a synthesizer's task with typed inputs (mtk features, mtk plot).
int run_task(Context& context, const std::string& synthesizer, const std::string& task, InputSpec input, const std::string& output,
             const OptionValues& options);

}  // namespace mtk::cli
