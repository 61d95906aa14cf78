#pragma once
// The joint layouts motion-ML code and pose estimators write positions in, and their
// hierarchy for the solve. A layout lists the file's joints in the file's order; joints
// the file does not have but a skeleton needs (a pelvis between the hips, a neck between
// the shoulders) are midpoints of two of them.

#include <mtk/math.hpp>

#include <string>
#include <vector>

namespace mtk::positions {

struct Midpoint {
  std::string name;
  int a = 0, b = 0;  // file columns
  int parent = -1;   // as in Layout::parents
};

struct Layout {
  std::string name, description;
  double default_fps = 30;
  std::vector<std::string> names;  // the file's columns
  // Per column, its parent: a column, or names.size() + k for midpoints[k], or -1 for the
  // root. Any order; one root.
  std::vector<int> parents;
  std::vector<Midpoint> midpoints;
  bool confidence = false;  // a fourth channel (x, y, z, confidence) is read
};

// "smpl22, smpl24, ..." for messages and help.
std::string layout_names();
// The layout named `wanted`, or for "auto" the only one with `columns` joints. Throws
// Error naming `source` for an unknown name, a count no layout has or several have, or a
// layout whose count is not `columns`.
Layout find_layout(const std::string& wanted, int columns, const std::string& source);

// The layout's joints, file columns and midpoints, ordered parents first (depth first from
// the root, as a skeleton lists them).
struct OrderedJoint {
  std::string name;
  int parent = -1;  // in this order
  int column = -1;  // the file column, or -1 for a midpoint of columns a and b
  int a = -1, b = -1;
};
struct OrderedLayout {
  std::vector<OrderedJoint> joints;
};
// Throws Error(bad_input) naming `source` when the parents are not one tree.
OrderedLayout order_layout(const Layout& layout, const std::string& source);
// frames x ordered joints, from frames x columns points.
std::vector<Vec3> ordered_positions(const OrderedLayout& ordered, const std::vector<Vec3>& points, int frames, int columns);
// The median over the clip of the median bone length: the scale noise is judged against.
double typical_bone_length(const std::vector<Vec3>& positions, int frames, const std::vector<int>& parents);

}  // namespace mtk::positions
