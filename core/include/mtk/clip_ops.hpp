#pragma once
// Whole-clip operations that several filters and plugins share: changes of basis (axis
// swaps, mirroring), length scaling, left/right joint pairing, hemisphere alignment.

#include <mtk/clip.hpp>

#include <string>
#include <vector>

namespace mtk {

// Expresses the clip in another basis: every offset, end site, translation and marker becomes
// M * v, every local rotation M * R * M^T. M must be orthogonal: a rotation (axis
// conversion; Acclaim axis frames turn along, so dof values are unchanged) or a
// reflection (mirroring; rotations stay proper because they are conjugated). World
// positions become M * p exactly.
void change_basis(Clip& clip, const Mat3& m);

// Multiplies every length (offsets, end sites, translations, markers) by `factor`.
void scale_lengths(Clip& clip, double factor);

// For every joint, the index of its left/right counterpart (itself if it has none), found
// by name: Left/Right and left/right anywhere in the name, l/r and L/R prefixes (CMU
// lfemur, LHipJoint, Daz lThigh), _L/_R, .L/.R, _l/_r suffixes; after any "namespace:".
// Only names whose counterpart exists pair up, and pairs are symmetric.
struct MirrorPairs {
  std::vector<int> partner;  // per joint: its counterpart, or itself
  std::vector<int> side;     // per joint: +1 left, -1 right, 0 centre (unpaired)
};
MirrorPairs mirror_pairs(const Skeleton& skeleton);
// The same pairing for any list of names (markers: LASI and RASI).
MirrorPairs mirror_pairs(const std::vector<std::string>& names);

// The rotation that turns the up axis `from` into `to` (identity if equal).
Mat3 up_axis_conversion(UpAxis from, UpAxis to);

}  // namespace mtk
