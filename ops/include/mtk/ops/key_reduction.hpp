#pragma once
// Key reduction: which frames of each animated track an exporter needs to keep so that,
// interpolated between the kept ones (rotations by slerp, translations linearly, as glTF's
// LINEAR does), every joint's world position stays within a tolerance of the original at
// every frame. The bound is on the whole chain (a hip's error moves the foot), as
// ozz-animation's optimizer keeps it: each joint is given a share of the tolerance by how
// far its descendants reach, its track reduced within that share, and the whole result
// checked by forward kinematics; where a frame is still out, every share is halved and
// the reduction redone.

#include <mtk/clip.hpp>
#include <mtk/options.hpp>

#include <functional>
#include <vector>

namespace mtk {

struct KeyReduction {
  std::vector<std::vector<int>> rotation_keys;     // per joint: kept frames, ascending, first and last always
  std::vector<std::vector<int>> translation_keys;  // per translation track (Motion::translated_joints order)
  double max_error = 0;                            // the largest world-position error left, the skeleton's units
  std::size_t kept() const;                        // keys kept over all tracks
};

// How a format interpolates a joint's rotation at frame f between keys at frames a and b
// (a < f < b). Empty: slerp of the motion's rotations (glTF's LINEAR). FBX interpolates
// its Euler-angle curves linearly, and says so with its own.
using RotationBetween = std::function<Quat(int joint, int a, int b, int f)>;

// `tolerance` in the skeleton's units (positive and finite, else Error(usage)).
KeyReduction reduce_keys(const Skeleton& skeleton, const Motion& motion, double tolerance, const RotationBetween& between = {});

// The exporter options that ask for it, the same for every format that offers it:
// keys=all|reduce and tolerance=METRES.
std::vector<OptionSpec> key_reduction_options();
// The tolerance in metres those options ask for, 0 for a key per frame.
double key_reduction_tolerance(const Options& options);

// The motion the reduction describes: every frame interpolated from the kept keys (what an
// importer sampling the reduced file at the clip's rate rebuilds).
Motion expand_keys(const Motion& motion, const KeyReduction& keys, const RotationBetween& between = {});

}  // namespace mtk
