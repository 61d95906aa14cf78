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
// The presets for the common skeletons: cmu-asf, hdm05, cmu-mb, cmu-daz, cmu-max, cmu-asf-hip,
// bandai-namco, mixamo.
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

// Retargeting onto a character: the output has exactly `character`'s skeleton (names,
// hierarchy, offsets, end sites; its motion is ignored) and the source's motion. Both
// skeletons are mapped onto the feature rig (`source_map`, `target_map`: "auto", a preset or
// a map file); each mapped target bone takes its source bone's world rotation after the
// two rest poses are aligned bone by bone (world bone directions; the hips and the chest
// by a full frame from their children either side), so a T-pose source drives an A-pose
// or oddly posed target. Unmapped target joints keep their rest pose. The hips move as the
// source's, scaled by the ratio of leg lengths unless `scale_root` is false.
struct CharacterSettings {
  std::string source_map = "auto";
  std::string target_map = "auto";
  bool scale_root = true;
  std::string character_name;  // the character's file, for messages
};
struct CharacterReport {
  std::vector<std::pair<std::string, std::string>> pairs;  // (target joint, source joint or joint@end)
  std::vector<std::string> unmapped_target;                // kept at rest
  std::vector<std::string> dropped_source;                 // not driving anything
  double root_scale = 1.0;
};
Clip retarget_to_character(const Clip& source, const Clip& character, const CharacterSettings& settings = {},
                           CharacterReport* report = nullptr);

}  // namespace mtk
