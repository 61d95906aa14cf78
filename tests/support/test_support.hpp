#pragma once
// Helpers shared by the tests: the built-in registry, in-memory import/export, running the
// mtk binary, data paths, temporary folders.

#include <mtk/plugin/registry.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace mtk::test {

namespace fs = std::filesystem;

fs::path sample(const std::string& name);  // examples/data/<name>
std::optional<fs::path> shared_data();     // ../shared/data if it exists
const Registry& registry();                // all built-in plugins

Clip import_text(const std::string& text, const std::string& name, const OptionValues& options = {},
                 std::vector<std::string>* warnings = nullptr);
Clip import_path(const fs::path& path, const OptionValues& options = {}, std::vector<std::string>* warnings = nullptr);
// The same through the importer named `from` (as --from names it).
Clip import_path_from(const fs::path& path, const std::string& from);
std::string export_text(const Clip& clip, const std::string& exporter, const OptionValues& options = {},
                        std::vector<std::string>* warnings = nullptr);
// Writes the clip to a file, the exporter chosen by its extension; returns the path.
fs::path export_path(const Clip& clip, const fs::path& path, const OptionValues& options = {});

// Runs `body` and returns the mtk::Error it throws; fails the test if it throws nothing.
Error error_of(const std::function<void()>& body);

struct RunResult {
  int status = -1;
  std::string out;
  std::string err;
};
// Runs the mtk binary with these arguments (shell-quoted) and extra environment assignments.
RunResult run_mtk(const std::vector<std::string>& args, const std::string& environment = "");
// Runs a shell command line (stdin from /dev/null), capturing its output.
RunResult run_command(const std::string& command);
std::string quote(const std::string& text);  // for the shell
bool have_tool(const std::string& name);     // on the PATH

// Blender importing `file` headless (tests/tools/blender_check.py, each bone's world head
// sampled at `frames`), run from a fresh empty folder: Blender loads every .so under
// ./plugins, and the tests' folder has mtk's test plugins there. `json` is its report line,
// empty when it printed none (then `output` says why).
struct BlenderReport {
  std::string json;
  std::string output;
};
BlenderReport blender_report(const fs::path& file, const std::vector<int>& frames = {});

// A fresh empty folder for this test, removed at exit.
fs::path temp_dir();

std::string read_file(const fs::path& path);
void write_file(const fs::path& path, const std::string& text);

// Every regular file under `root` with one of these (lower-case) extensions, sorted.
std::vector<fs::path> files_with_extension(const fs::path& root, const std::vector<std::string>& extensions);

}  // namespace mtk::test
