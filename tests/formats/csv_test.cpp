#include <mtk/fk.hpp>

#include "test_support.hpp"

#include <sstream>

namespace mtk {
namespace {

std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::string cell;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      char c = line[i];
      if (quoted) {
        if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
          cell += '"', ++i;
        else if (c == '"')
          quoted = false;
        else
          cell += c;
      } else if (c == '"')
        quoted = true;
      else if (c == ',')
        row.push_back(cell), cell.clear();
      else
        cell += c;
    }
    row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

TEST(CsvExport, PositionsAreWorldFkWithTimeColumn) {
  Clip clip = test::import_path(test::sample("07_01.amc"));
  auto rows = parse_csv(test::export_text(clip, "csv"));
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(clip.motion.frame_count()) + 1);
  ASSERT_EQ(rows[0].size(), 1 + 3 * static_cast<std::size_t>(clip.skeleton.size()));
  EXPECT_EQ(rows[0][0], "time");
  EXPECT_EQ(rows[0][1], "root.x");
  EXPECT_EQ(rows[0][6], "lhipjoint.z");
  auto p = world_positions(clip);
  const int f = 100;
  EXPECT_NEAR(std::stod(rows[f + 1][0]), f / 120.0, 1e-6);
  int j = clip.skeleton.find("lfoot");
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(std::stod(rows[f + 1][1 + 3 * j + a]), p[static_cast<std::size_t>(f * clip.skeleton.size() + j)][a], 1e-6);
}

TEST(CsvExport, EulerColumnsAreTheSourceChannelValues) {
  Clip clip = test::import_path(test::sample("07_01.amc"));
  auto rows = parse_csv(test::export_text(clip, "csv", {{"rotations", "euler"}}));
  // 07_01.amc frame 1: "root 8.87208 15.7511 -31.7081 5.5217 4.9122 3.70117" (dofs rx ry rz).
  auto& header = rows[0];
  auto column = [&](const std::string& name) { return std::find(header.begin(), header.end(), name) - header.begin(); };
  EXPECT_NEAR(std::stod(rows[1][static_cast<std::size_t>(column("root.rx"))]), 5.5217, 1e-6);
  EXPECT_NEAR(std::stod(rows[1][static_cast<std::size_t>(column("root.rz"))]), 3.70117, 1e-6);
}

TEST(CsvExport, QuaternionColumnsAndUnitConversion) {
  Clip clip = test::import_path(test::sample("07_01.amc"));
  auto rows = parse_csv(test::export_text(clip, "csv", {{"rotations", "quaternion"}, {"unit", "m"}}));
  auto& header = rows[0];
  ASSERT_EQ(header.size(), 1 + 7 * static_cast<std::size_t>(clip.skeleton.size()));
  EXPECT_EQ(header[1 + 3 * clip.skeleton.size()], "root.qw");
  auto p = world_positions(clip);
  EXPECT_NEAR(std::stod(rows[1][2]), p[0].y() * clip.metadata.metres_per_unit, 1e-6);
}

TEST(CsvExport, HierarchyTableBesideTheOutput) {
  Clip clip = test::import_path(test::sample("07_01.amc"));
  clip.skeleton[1].name = "left, \"hip\"";  // needs quoting
  MemoryOutputSink sink("out/walk.csv");
  CollectedDiagnostics d;
  test::registry().write(test::registry().exporter_for("", "csv"), clip, sink, {}, d);
  auto header = parse_csv(sink.text())[0];
  EXPECT_EQ(header[4], "left, \"hip\".x");
  auto table = parse_csv(sink.sibling_text("out/walk_hierarchy.csv"));
  ASSERT_EQ(table.size(), static_cast<std::size_t>(clip.skeleton.size()) + 1);
  EXPECT_EQ(table[0][0], "joint");
  EXPECT_EQ(table[2][0], "left, \"hip\"");
  EXPECT_EQ(table[3][1], "left, \"hip\"");  // lfemur's parent
  EXPECT_EQ(table[3][5], "rx ry rz");
}

}  // namespace
}  // namespace mtk
