#pragma once
// Acclaim ASF (skeleton) and AMC (motion), as used by the CMU Graphics Lab database.
//
// Mapping to mtk's model: every ASF bone B becomes a joint placed at B's start (its
// parent's end), so the joint's offset is the parent bone's vector direction * length in
// the global rest frame; each leaf bone ends in an end site at its tip. The root is a
// joint at the ASF root position. Rotation channels are the bone's dofs in file order
// with RotationComposition::first_innermost (for "dof rx ry rz", M = Rz Ry Rx) about the
// bone's axis frame C ("axis a b c XYZ", built the same way): local = C M C^-1.

#include <mtk/clip.hpp>
#include <mtk/io.hpp>

#include <string>
#include <vector>

namespace mtk::asf_amc {

struct Skeleton {
  mtk::Skeleton joints;               // root first, then bones depth-first in :hierarchy order
  std::vector<Vec3> bone_vector;      // per joint: direction * length in the rest frame (zero for the root)
  std::string name;                   // :name
  std::string documentation;          // :documentation text
  double length_multiplier = 1;       // :units length
  double stated_metres_per_unit = 0;  // set when :units length names a unit (m, cm, mm, in)
  std::string stated_unit_name;
  bool degrees = true;  // :units angle
  std::string file;
};

Skeleton read_asf(const InputSource& source, Diagnostics& diagnostics);

// Metres per ASF length unit: the unit :units length names, else the CMU convention,
// (1/length_multiplier) inch.
double metres_per_unit(const Skeleton& skeleton);
std::string unit_name(const Skeleton& skeleton);  // "cmu", "cm", "(1/0.5) in"...

// `frame_rate` in frames per second (AMC files do not record one); `max_memory_mb` bounds
// the motion (0: motion_budget_bytes' default).
Clip read_amc(const InputSource& source, const Skeleton& skeleton, double frame_rate, double max_memory_mb, Diagnostics& diagnostics);

// A clip of the skeleton alone (no frames), for `mtk info skeleton.asf`.
Clip skeleton_clip(const Skeleton& skeleton);

// CMU trials recorded at 60 fps (the rest are 120), from CMU's index; 0 if the file name
// is not a CMU trial name (NN_MM.amc).
double cmu_frame_rate(const std::string& file_name);

}  // namespace mtk::asf_amc
