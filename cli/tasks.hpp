#pragma once
// Running a synthesizer's tasks (train, eval, bench-...) from the command line. The flags
// after the synthesizer's name are the task's own options, as the plugin declares them:
// `--KEY VALUE`, `--KEY=VALUE`, or `--KEY` alone for a boolean; `--data PATH` (repeatable)
// and `-o PATH` are the task's inputs and output; `--help` lists the options.

#include "cli.hpp"

#include <string>
#include <vector>

namespace mtk::cli {

// Returns the exit status.
int run_synthesizer_task(Context& context, const std::string& synthesizer, const std::string& task,
                         const std::vector<std::string>& args);

}  // namespace mtk::cli
