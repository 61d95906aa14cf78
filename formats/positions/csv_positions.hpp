#pragma once
// mtk's own positions CSV (the csv exporter's: time, then <Joint>.x/.y/.z per joint, other
// columns ignored) and its hierarchy file (<stem>_hierarchy.csv: joint, parent, ...), read
// back as positions for the solve.

#include "layouts.hpp"

#include <mtk/io.hpp>

#include <optional>
#include <string>
#include <vector>

namespace mtk::positions {

struct CsvPositions {
  std::vector<std::string> names;  // the joints, in the columns' order
  std::vector<Vec3> points;        // frames x joints
  int frames = 0;
  double fps = 0;                // from the time column (0 for a single frame)
  std::optional<Layout> layout;  // from the hierarchy file, when there is one
  std::string hierarchy_file;    // which one was read
};

// True for text that begins as mtk's positions CSV does ("time," then a "<name>.x" column).
bool looks_like_positions_csv(std::string_view head);

// `hierarchy`: the file the user named (--opt hierarchy_file=), or empty for <stem>_hierarchy.csv
// beside the source, if it exists. Throws Error(bad_input) with file:line for a malformed
// row, a column that is not a number, or a hierarchy that names joints the CSV lacks.
CsvPositions read_positions_csv(const InputSource& source, const std::string& hierarchy, double budget_bytes);

}  // namespace mtk::positions
