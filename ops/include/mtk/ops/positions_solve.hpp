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
// continuous in time); a leaf its parent's. Each bone is aimed from where the solve put
// its joint, so noise does not add up along a chain. The root carries the translation. On
// positions of a real skeleton (constant bone lengths) the clip reproduces them exactly.
//
// Before the solve, a caller may fill missing positions (fill_missing_positions) and
// smooth noisy ones (estimate_position_noise, then smooth_positions): a real skeleton's
// bones keep their length, so how much the lengths vary says how noisy the positions are.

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

// Fills each joint's missing (non-finite) positions (frames x joint_names, frame-major) by
// linear interpolation in time between its nearest known frames, holding the first and last
// known ones. Returns how many points were filled. Throws Error(bad_input) naming `source` and the joint when a joint has no
// known position in any frame.
std::size_t fill_missing_positions(std::vector<Vec3>& positions, int frames, const std::vector<std::string>& joint_names,
                                   const std::string& source);

// The noise per coordinate of the positions, estimated from the spread of each bone's length
// over the clip (the median over bones of 1.4826 MAD / sqrt 2, as a bone's length varies by
// the two ends' noise along it). 0 for positions of a rigid skeleton.
double estimate_position_noise(const std::vector<Vec3>& positions, int frames, const PositionsLayout& layout);

// Smooths every joint's track with a Whittaker smoother (least squares with a penalty on
// third differences, so velocity and acceleration are kept), its strength chosen so that
// the smoothed tracks differ from the input by `noise` per coordinate (the discrepancy
// principle). Returns the strength (0 when `noise` is 0 or the clip too short).
double smooth_positions(std::vector<Vec3>& positions, int frames, int joints, double noise);

}  // namespace mtk
