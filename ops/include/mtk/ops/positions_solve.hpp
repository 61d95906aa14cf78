#pragma once
// Joint positions to a rigged clip: what pose estimators and motion generators write
// (frames x joints x 3) made into rotations on a skeleton that any exporter takes.
//
// Bone lengths are the median over the clip of each joint's distance to its parent; the
// rest pose is the clip's first frame with every bone at that length. Each frame's world
// rotations: a joint with several children takes the rotation that best maps its rest
// child offsets onto the observed ones (Kabsch: the hip line and the shoulder line fix the
// pelvis' and chest's twist); a joint with one child the smallest rotation from its
// parent's orientation that points its bone at the child (no twist of its own, so it is
// continuous in time); a leaf its parent's. The root carries the translation. On positions
// of a real skeleton (constant bone lengths) the clip reproduces them exactly.

#include <mtk/clip.hpp>

#include <string>
#include <vector>

namespace mtk {

struct PositionsLayout {
  std::vector<std::string> names;
  std::vector<int> parents;  // -1 for the root; each parent before its children
};

struct PositionsFit {
  double mean_error = 0, max_error = 0;  // joint positions of the clip against the input, the input's units
  std::vector<double> joint_max_error;   // per joint
};

// `positions`: frames x joints, frame-major. Throws Error(bad_input) naming `source` for a
// layout that is not a tree in order, a joint count that does not match, or positions
// that are not finite.
Clip clip_from_positions(const std::vector<Vec3>& positions, int frames, const PositionsLayout& layout, double fps,
                         const std::string& source, PositionsFit* fit = nullptr);

}  // namespace mtk
