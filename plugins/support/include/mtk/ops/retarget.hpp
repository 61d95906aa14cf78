#pragma once
// Selecting and renaming joints onto a target joint set, keeping world positions.

#include <mtk/clip.hpp>

#include <string>
#include <utility>
#include <vector>

namespace mtk {

// (target, source) pairs; a source "joint@end" is that joint's End Site, and a source name
// also matches after a namespace prefix ("mixamorig7:Hips").
using JointMap = std::vector<std::pair<std::string, std::string>>;

// A joint as a map names it: its index (-1 if the skeleton has none) and whether its End
// Site is meant.
struct JointSource {
  int joint = -1;
  bool end_site = false;
};
// Finds "joint" or "joint@end", also after a namespace prefix ("mixamorig7:Hips" for Hips).
JointSource find_joint_source(const Skeleton& skeleton, const std::string& name);

struct RetargetPreset {
  const char* name;
  const char* description;
  JointMap map;  // onto the feature rig (<mtk/ops/feature_rig.hpp>)
};
// The presets for the common skeletons: cmu-asf, hdm05, cmu-mb, cmu-daz, cmu-max, cmu-asf-hip, mixamo.
const std::vector<RetargetPreset>& retarget_presets();
// "cmu-asf, hdm05, ...", for help texts.
std::string retarget_preset_names();

// The map `which` names for `skeleton`: "auto" (the first preset all of whose sources the
// skeleton has), a preset name, or a map file ("Target Source" lines, # comments). Throws
// Error(bad_input) naming what is missing when the map does not fit.
JointMap joint_map(const Skeleton& skeleton, const std::string& which);

// The clip on the map's targets. exact: a joint whose dropped ancestors move it off its rest
// offset gets a translation track, so world positions stay exactly; otherwise rest offsets.
Clip retarget(const Clip& clip, const JointMap& map, bool exact = true);

}  // namespace mtk
