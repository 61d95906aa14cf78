#pragma once
// Selecting and renaming joints onto a target joint set, keeping world positions.

#include <mtk/clip.hpp>

#include <optional>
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
// bandai-namco, mixamo, cc-iclone, pfnn, pymo, bvh-python, bvh-toolbox.
const std::vector<RetargetPreset>& retarget_presets();
// "cmu-asf, hdm05, ...", for help texts.
std::string retarget_preset_names();

// The map `which` names for the clip's skeleton: "auto" (the first preset all of whose
// sources the skeleton has, else match_feature_rig), "match" (match_feature_rig even where a
// preset fits), a preset name, or a map file ("Target Source" lines, # comments). Throws Error(bad_input) naming what is missing when the
// map does not fit. `how`, if given, receives where the map came from ("preset cmu-mb",
// "map file F", "matched by shape and names").
JointMap joint_map(const Clip& clip, const std::string& which, std::string* how = nullptr);

// Maps an unknown skeleton onto the feature rig from its rest pose (else its first frame:
// some rigs keep their rest pose in rotations), with names as hints:
// the legs are the two chains ending lowest, the head chain the one ending highest, the hips
// where they meet, the arms the two long branches off the spine; the knee and elbow start
// the second of a limb's two longest consecutive bones (clavicles, hip joints and twist bones
// are passed over) unless a name says knee or elbow; left and right come from names, else
// from the rest pose (toes point forward). nullopt, with the reason in `why_not`, when the
// skeleton does not have that shape.
std::optional<JointMap> match_feature_rig(const Clip& clip, std::string* why_not = nullptr);

// A map as map-file text ("Target Source" lines), to save and edit.
std::string joint_map_text(const JointMap& map);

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
// follow: a planted foot drifts as the source's does, by the same distance (so a retarget
// onto the source's own skeleton stays the identity); lock: it holds still.
enum class FootPlanting { off, follow, lock };
struct CharacterSettings {
  std::string source_map = "auto";
  std::string target_map = "auto";
  bool scale_root = true;
  // Feet planted in the source stay planted: where the source's ankle or toe is in contact
  // (detect_contacts), two-bone IK on the character's legs holds the foot where it stands.
  FootPlanting plant_feet = FootPlanting::follow;
  std::string character_name;  // the character's file, for messages
};
struct CharacterReport {
  std::vector<std::pair<std::string, std::string>> pairs;  // (target joint, source joint or joint@end)
  std::vector<std::string> unmapped_target;                // kept at rest
  std::vector<std::string> dropped_source;                 // not driving anything
  double root_scale = 1.0;
  // Added to the hips' height (character units) so feet in contact stand where the
  // character's rest pose has them above its floor.
  double ground_lift = 0.0;
  // Where each side's map onto the feature rig came from ("preset cmu-asf", "matched by
  // shape and names"), and the maps.
  std::string source_map, target_map;
  JointMap source_joint_map, target_joint_map;
};
Clip retarget_to_character(const Clip& source, const Clip& character, const CharacterSettings& settings = {},
                           CharacterReport* report = nullptr);

}  // namespace mtk
