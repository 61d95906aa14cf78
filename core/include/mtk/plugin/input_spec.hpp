#pragma once
// What names a command's input: see <mtk/plugin/input.hpp> for the calls that expand and
// read it. Apart so that the plugin interfaces (a synthesizer task's data) can hold one.

#include <filesystem>
#include <string>
#include <vector>

namespace mtk {

struct InputSpec {
  // Files; folders (their motion files, recursively); or patterns that mtk expands itself,
  // so a quoted one works on any shell: '*' and '?' and '[...]' within a name, '**' for
  // any depth of folders ("mocap/**/*.amc").
  std::vector<std::string> paths;
  std::string from;                  // importer name; empty: by extension, then by content
  std::string skeleton;              // ASF of AMC inputs; empty: found beside each
  std::vector<std::string> options;  // KEY=VALUE; "in.KEY" / "out.KEY" pick a side
};

// One file an InputSpec names, and where it sits below what named it: its path under the
// folder or under a pattern's fixed part ("mocap/**/*.amc" -> "07/07_01.amc"), or its
// file name when it was named itself. Folder conversions write to OUT/relative.
struct InputFile {
  std::filesystem::path path;
  std::filesystem::path relative;
};

}  // namespace mtk
