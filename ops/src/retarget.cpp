#include <mtk/ops/feature_rig.hpp>
#include <mtk/ops/retarget.hpp>

#include <mtk/detail/text_scanner.hpp>
#include <mtk/fk.hpp>
#include <mtk/io.hpp>

#include <algorithm>
#include <cmath>

namespace mtk {

namespace {

JointMap rig_map(std::initializer_list<const char*> sources) {
  JointMap m;
  std::size_t i = 0;
  for (const char* s : sources) m.emplace_back(feature_rig::names[i++], s);
  return m;
}

}  // namespace

const std::vector<RetargetPreset>& retarget_presets() {
  static const std::vector<RetargetPreset> all = {
      {"cmu-asf", "CMU ASF/AMC bone names",
       rig_map({"root", "lfemur", "ltibia", "lfoot", "ltoes", "rfemur", "rtibia", "rfoot", "rtoes", "upperback", "thorax", "upperneck",
                "head", "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist"})},
      {"hdm05", "HDM05 ASF/AMC (the CMU bone names)",
       rig_map({"root", "lfemur", "ltibia", "lfoot", "ltoes", "rfemur", "rtibia", "rfoot", "rtoes", "upperback", "thorax", "upperneck",
                "head", "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist"})},
      {"cmu-mb", "CMU BVH, cgspeed MotionBuilder-friendly (Hips, LeftUpLeg, ...)",
       rig_map({"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "Spine",
                "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"})},
      {"cmu-daz", "CMU BVH, cgspeed Daz/Poser-friendly (hip, lThigh, ...; toes from the foot's End Site)",
       rig_map({"hip", "lThigh", "lShin", "lFoot", "lFoot@end", "rThigh", "rShin", "rFoot", "rFoot@end", "abdomen", "chest", "neck", "head",
                "lShldr", "lForeArm", "lHand", "rShldr", "rForeArm", "rHand"})},
      {"cmu-max", "CMU BVH, cgspeed 3ds Max-friendly (Hips, LeftHip, LeftKnee, ...)",
       rig_map({"Hips", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "RightHip", "RightKnee", "RightAnkle", "RightToe", "Chest", "Chest2",
                "Neck", "Head", "LeftShoulder", "LeftElbow", "LeftWrist", "RightShoulder", "RightElbow", "RightWrist"})},
      {"cmu-asf-hip", "CMU ASF bone names under a root called hip (some BVH conversions)",
       rig_map({"hip", "lfemur", "ltibia", "lfoot", "ltoes", "rfemur", "rtibia", "rfoot", "rtoes", "upperback", "thorax", "upperneck",
                "head", "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist"})},
      {"bandai-namco", "Bandai Namco Research Motiondataset (Hips, UpperLeg_L, LowerLeg_L, ...)",
       rig_map({"Hips", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", "UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R", "Spine", "Chest",
                "Neck", "Head", "UpperArm_L", "LowerArm_L", "Hand_L", "UpperArm_R", "LowerArm_R", "Hand_R"})},
      {"mixamo", "Mixamo rigs (mixamorig:Hips, ...; any namespace prefix)",
       rig_map({"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "Spine1",
                "Spine2", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"})},
      // Later presets are tried after the ones above, so adding them changed no earlier match.
      {"cc-iclone", "Character Creator / iClone rigs (CC_Base_Hip, CC_Base_L_Thigh, ...; twist and share bones left at rest)",
       rig_map({"CC_Base_Hip", "CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_L_Foot", "CC_Base_L_ToeBase", "CC_Base_R_Thigh",
                "CC_Base_R_Calf", "CC_Base_R_Foot", "CC_Base_R_ToeBase", "CC_Base_Spine01", "CC_Base_Spine02", "CC_Base_NeckTwist02",
                "CC_Base_Head", "CC_Base_L_Upperarm", "CC_Base_L_Forearm", "CC_Base_L_Hand", "CC_Base_R_Upperarm", "CC_Base_R_Forearm",
                "CC_Base_R_Hand"})},
      {"pfnn", "the PFNN / Holden hierarchy (Hips, LHipJoint, LeftUpLeg, LowerBack, Spine, Spine1, Neck, Neck1, ...)",
       rig_map({"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "Spine",
                "Spine1", "Neck1", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"})},
      {"pymo", "the PyMO samples (Hips, Spine, Head: the spine is one joint, shared by Spine and Spine1; Neck1 is the head's base)",
       rig_map({"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "Spine",
                "Spine", "Head", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"})},
      {"bvh-python",
       "the bvh-python mocapbank sample (Hips, LeftHip, LeftKnee, LeftAnkle, Chest, Chest2, ...; toes from the ankle's End Site)",
       rig_map({"Hips", "LeftHip", "LeftKnee", "LeftAnkle", "LeftAnkle@end", "RightHip", "RightKnee", "RightAnkle", "RightAnkle@end",
                "Chest", "Chest2", "Neck", "Head", "LeftShoulder", "LeftElbow", "LeftWrist", "RightShoulder", "RightElbow", "RightWrist"})},
      {"bvh-toolbox", "the bvh-toolbox samples (Hips, LeftUpLeg, ..., no toes: the foot's End Site)",
       rig_map({"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftFoot@end", "RightUpLeg", "RightLeg", "RightFoot", "RightFoot@end", "Spine",
                "Spine1", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"})},
  };
  return all;
}

std::string retarget_preset_names() {
  std::string out;
  for (const auto& p : retarget_presets()) out += (out.empty() ? "" : ", ") + std::string(p.name);
  return out;
}

namespace {

JointMap read_map_file(const std::string& path) {
  InputSource source = InputSource::from_file(path);
  TextScanner in(source.bytes(), source.name());
  JointMap map;
  for (;;) {
    in.skip_space();
    if (in.at_end()) break;
    if (in.peek() == '#') {
      in.next_line();
      continue;
    }
    std::string target(in.word_in_line());
    in.skip_blank();
    if (in.at_line_end()) in.fail("map line needs a target and a source joint name");
    std::string source_name(in.word_in_line());
    in.expect_line_end("the source joint name");
    for (const auto& [t, s] : map)
      if (t == target) in.fail("target '" + target + "' mapped twice");
    map.emplace_back(target, source_name);
  }
  if (map.empty()) throw Error(ErrorCode::bad_input, "joint map is empty", SourceLocation{path, 0, 0});
  return map;
}

using Source = JointSource;

}  // namespace

JointSource find_joint_source(const Skeleton& skeleton, const std::string& name) {
  Source s;
  std::string joint = name;
  if (joint.size() > 4 && joint.compare(joint.size() - 4, 4, "@end") == 0) {
    joint.resize(joint.size() - 4);
    s.end_site = true;
  }
  s.joint = skeleton.find(joint);
  if (s.joint < 0)
    for (int j = 0; j < skeleton.size(); ++j) {
      const std::string& n = skeleton[j].name;
      std::size_t colon = n.rfind(':');
      if (colon != std::string::npos && n.compare(colon + 1, std::string::npos, joint) == 0) {
        s.joint = j;
        break;
      }
    }
  if (s.joint >= 0 && s.end_site && !skeleton[s.joint].end_site) s.joint = -1;
  return s;
}

namespace {

Source resolve(const Skeleton& skeleton, const std::string& name) { return find_joint_source(skeleton, name); }

std::vector<std::string> missing(const Skeleton& skeleton, const JointMap& map) {
  std::vector<std::string> out;
  for (const auto& [target, source] : map)
    if (resolve(skeleton, source).joint < 0) out.push_back(source + " (for " + target + ")");
  return out;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

JointMap joint_map(const Clip& clip, const std::string& which, std::string* how) {
  const Skeleton& skeleton = clip.skeleton;
  auto matched = [&](const std::string& closest) {
    std::string why_not;
    if (auto map = match_feature_rig(clip, &why_not)) {
      if (how) *how = "matched by shape and names";
      return *map;
    }
    throw Error(ErrorCode::bad_input,
                (closest.empty() ? std::string() : "no retarget preset fits this skeleton (closest: " + closest + ") and ") +
                    "matching by shape failed: " + why_not + "; pass map=FILE");
  };
  if (which == "match") return matched("");
  if (which == "auto") {
    std::string closest;
    std::size_t fewest = SIZE_MAX;
    for (const auto& p : retarget_presets()) {
      auto gone = missing(skeleton, p.map);
      if (gone.empty()) {
        if (how) *how = "preset " + std::string(p.name);
        return p.map;
      }
      if (gone.size() < fewest) {
        fewest = gone.size();
        closest = std::string(p.name) + " lacks " + join(gone);
      }
    }
    return matched(closest);
  }
  auto preset =
      std::find_if(retarget_presets().begin(), retarget_presets().end(), [&](const RetargetPreset& p) { return which == p.name; });
  const bool is_preset = preset != retarget_presets().end();
  JointMap map = is_preset ? preset->map : read_map_file(which);
  auto gone = missing(skeleton, map);
  if (!gone.empty()) throw Error(ErrorCode::bad_input, "retarget map " + which + ": joints not in the skeleton: " + join(gone));
  if (how) *how = (is_preset ? "preset " : "map file ") + which;
  return map;
}

Clip retarget(const Clip& clip, const JointMap& map, bool exact) {
  const Skeleton& src = clip.skeleton;
  const Motion& motion = clip.motion;
  struct Target {
    std::string name;
    Source source;
    double order;  // position in the source hierarchy, so parents come first
  };
  std::vector<Target> targets;
  for (const auto& [t, s] : map) {
    Source r = resolve(src, s);
    targets.push_back({t, r, r.joint + (r.end_site ? 0.5 : 0.0)});
  }
  std::stable_sort(targets.begin(), targets.end(), [](const Target& a, const Target& b) { return a.order < b.order; });
  const int n = static_cast<int>(targets.size());
  // Target index of each mapped source joint (end-site targets are leaves).
  std::vector<int> target_of(static_cast<std::size_t>(src.size()), -1);
  for (int t = 0; t < n; ++t)
    if (!targets[static_cast<std::size_t>(t)].source.end_site)
      target_of[static_cast<std::size_t>(targets[static_cast<std::size_t>(t)].source.joint)] = t;
  auto parent_of = [&](const Target& t) {
    int j = t.source.end_site ? t.source.joint : src[t.source.joint].parent;
    for (; j >= 0; j = src[j].parent)
      if (target_of[static_cast<std::size_t>(j)] >= 0) return target_of[static_cast<std::size_t>(j)];
    return -1;
  };

  const std::vector<Vec3> rest = rest_positions(src);
  auto rest_position = [&](const Source& s) {
    Vec3 p = rest[static_cast<std::size_t>(s.joint)];
    return s.end_site ? Vec3(p + *src[s.joint].end_site) : p;
  };
  Clip out;
  out.metadata = clip.metadata;
  for (int t = 0; t < n; ++t) {
    const Target& target = targets[static_cast<std::size_t>(t)];
    Joint j;
    j.name = target.name;
    j.parent = parent_of(target);
    Vec3 base = j.parent < 0 ? Vec3::Zero() : rest_position(targets[static_cast<std::size_t>(j.parent)].source);
    j.offset = rest_position(target.source) - base;
    j.channels = j.parent < 0 ? std::vector<Channel>{Channel::tx, Channel::ty, Channel::tz, Channel::rz, Channel::ry, Channel::rx}
                              : std::vector<Channel>{Channel::rz, Channel::ry, Channel::rx};
    out.skeleton.joints.push_back(std::move(j));
  }

  // World transforms of the source, then each target relative to its new parent.
  const int frames = motion.frame_count();
  const auto sj = static_cast<std::size_t>(src.size());
  std::vector<Quat> world_rotation(static_cast<std::size_t>(frames) * sj);
  std::vector<Vec3> world_position(static_cast<std::size_t>(frames) * sj);
  for (int f = 0; f < frames; ++f)
    world_pose(src, motion, f, std::span<Quat>(&world_rotation[static_cast<std::size_t>(f) * sj], sj),
               std::span<Vec3>(&world_position[static_cast<std::size_t>(f) * sj], sj));
  auto rotation_at = [&](int f, const Source& s) {
    return world_rotation[static_cast<std::size_t>(f) * sj + static_cast<std::size_t>(s.joint)];
  };
  auto position_at = [&](int f, const Source& s) {
    Vec3 p = world_position[static_cast<std::size_t>(f) * sj + static_cast<std::size_t>(s.joint)];
    return s.end_site ? Vec3(p + rotation_at(f, s) * *src[s.joint].end_site) : p;
  };
  const double tolerance = 1e-9 * std::max(1.0, rest_height(src, clip.metadata.up));
  std::vector<int> translated;
  for (int t = 0; t < n; ++t) {
    const Joint& j = out.skeleton[t];
    bool moves = j.parent < 0;
    for (int f = 0; f < frames && !moves && exact; ++f) {
      const Source& parent = targets[static_cast<std::size_t>(j.parent)].source;
      Vec3 local =
          rotation_at(f, parent).conjugate() * (position_at(f, targets[static_cast<std::size_t>(t)].source) - position_at(f, parent));
      moves = (local - j.offset).norm() > tolerance;
    }
    if (moves) translated.push_back(t);
  }
  out.motion = Motion(frames, n, motion.frame_rate, translated);
  for (int f = 0; f < frames; ++f) {
    for (int t = 0; t < n; ++t) {
      const Target& target = targets[static_cast<std::size_t>(t)];
      const int p = out.skeleton[t].parent;
      // An End Site has no rotation of its own: it turns with its joint.
      const Quat world = rotation_at(f, target.source);
      const Quat parent_world = p < 0 ? Quat::Identity() : rotation_at(f, targets[static_cast<std::size_t>(p)].source);
      out.motion.rotation(f, t) = (parent_world.conjugate() * world).normalized();
      const int track = out.motion.track_of(t);
      if (track >= 0) {
        Vec3 parent_position = p < 0 ? Vec3::Zero() : position_at(f, targets[static_cast<std::size_t>(p)].source);
        out.motion.translation(f, track) = parent_world.conjugate() * (position_at(f, target.source) - parent_position);
      }
    }
  }
  // Contacts follow their joints onto the targets' names; a dropped joint's are dropped.
  const Contacts& contacts = clip.contacts;
  std::vector<std::pair<std::size_t, std::string>> kept;  // (source column, target name)
  for (std::size_t c = 0; c < contacts.joints.size(); ++c) {
    const Source s = resolve(src, contacts.joints[c]);
    for (const Target& target : targets)
      if (s.joint >= 0 && target.source.joint == s.joint && target.source.end_site == s.end_site) kept.emplace_back(c, target.name);
  }
  if (!kept.empty()) {
    const std::size_t from = contacts.joints.size(), to = kept.size();
    out.contacts.flags.resize(static_cast<std::size_t>(frames) * to);
    for (const auto& [column, name] : kept) out.contacts.joints.push_back(name);
    for (std::size_t f = 0; f < static_cast<std::size_t>(frames); ++f)
      for (std::size_t k = 0; k < to; ++k) out.contacts.flags[f * to + k] = contacts.flags[f * from + kept[k].first];
  }
  return out;
}

}  // namespace mtk
