#include "channels.hpp"

#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/feature_rig.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/ops/retarget.hpp>

#include <algorithm>
#include <map>
#include <optional>

namespace mtk {

namespace {

using namespace feature_rig;

// Rest positions (in metres) of what a map names, joints or End Sites.
Vec3 rest_point(const Skeleton& skeleton, const std::vector<Vec3>& rest, const JointSource& s, double metres) {
  Vec3 p = rest[static_cast<std::size_t>(s.joint)];
  if (s.end_site) p += *skeleton[s.joint].end_site;
  return p * metres;
}

// The rotation taking the frame (primary, secondary) of one skeleton onto another's.
Quat frame_alignment(const Vec3& from_primary, const Vec3& from_secondary, const Vec3& to_primary, const Vec3& to_secondary) {
  auto frame = [](const Vec3& primary, const Vec3& secondary) {
    Mat3 m;
    const Vec3 x = primary.normalized();
    const Vec3 z = x.cross(secondary).normalized();
    m.col(0) = x;
    m.col(1) = z.cross(x);
    m.col(2) = z;
    return m;
  };
  return Quat(frame(to_primary, to_secondary) * frame(from_primary, from_secondary).transpose()).normalized();
}

}  // namespace

Clip retarget_to_character(const Clip& source_clip, const Clip& character, const CharacterSettings& settings, CharacterReport* report) {
  const Clip source = to_up_axis(source_clip, character.metadata.up);
  const Skeleton& ss = source.skeleton;
  const Skeleton& ts = character.skeleton;
  auto rig_sources = [](const Skeleton& skeleton, const std::string& which) {
    std::map<std::string, std::string> by_rig;
    for (const auto& [rig, name] : joint_map(skeleton, which)) by_rig[rig] = name;
    return by_rig;
  };
  const auto source_names = rig_sources(ss, settings.source_map);
  std::map<std::string, std::string> target_names;
  try {
    target_names = rig_sources(ts, settings.target_map);
  } catch (const Error& e) {
    // Say which skeleton, and which option maps it.
    std::string message = e.message();
    if (const auto at = message.rfind("pass map="); at != std::string::npos) message.replace(at, 9, "pass to_map=");
    throw Error(e.code(), message).with_file(settings.character_name.empty() ? "the character" : settings.character_name);
  }

  // Rig joint -> (source, target), where both skeletons have it and the target's is a joint.
  std::array<std::optional<std::pair<JointSource, JointSource>>, joint_count> pair;
  for (int r = 0; r < joint_count; ++r) {
    const auto s = source_names.find(names[static_cast<std::size_t>(r)]);
    const auto t = target_names.find(names[static_cast<std::size_t>(r)]);
    if (s == source_names.end() || t == target_names.end()) continue;
    const JointSource sj = find_joint_source(ss, s->second), tj = find_joint_source(ts, t->second);
    if (sj.joint >= 0 && tj.joint >= 0 && !tj.end_site) pair[static_cast<std::size_t>(r)] = std::make_pair(sj, tj);
  }
  if (!pair[hips])
    throw Error(ErrorCode::bad_input, "retarget to a character needs the hips of both skeletons mapped; the maps found no pair for Hips");
  auto has = [&](int r) { return r >= 0 && pair[static_cast<std::size_t>(r)].has_value(); };

  // The driver of each target joint: its rig joint's source, else a source joint of the
  // same name (fingers, clavicles, twist bones two rigs share), else none (kept at rest).
  const std::size_t target_count = static_cast<std::size_t>(ts.size());
  std::vector<JointSource> driver(target_count);
  std::vector<int> rig_of(target_count, -1);
  for (int r = 0; r < joint_count; ++r)
    if (has(r)) {
      const auto& [sj, tj] = *pair[static_cast<std::size_t>(r)];
      driver[static_cast<std::size_t>(tj.joint)] = sj;
      rig_of[static_cast<std::size_t>(tj.joint)] = r;
    }
  for (int j = 0; j < ts.size(); ++j)
    if (driver[static_cast<std::size_t>(j)].joint < 0) driver[static_cast<std::size_t>(j)].joint = ss.find(ts[j].name);
  auto driven = [&](int j) { return j >= 0 && driver[static_cast<std::size_t>(j)].joint >= 0; };

  const std::vector<Vec3> source_rest = rest_positions(ss), target_rest = rest_positions(ts);
  const double sm = source.metadata.metres_per_unit, tm = character.metadata.metres_per_unit;
  // Rest positions, in metres, of a target joint and of what drives it.
  auto rest_target = [&](int j) { return target_rest[static_cast<std::size_t>(j)] * tm; };
  auto rest_source = [&](int j) { return rest_point(ss, source_rest, driver[static_cast<std::size_t>(j)], sm); };
  auto target_of = [&](int r) { return has(r) ? pair[static_cast<std::size_t>(r)]->second.joint : -1; };

  // Rest alignment per target joint: the target's rest world rotation (identity) times
  // `align` points its bone as the source's rest bone points, so that at frame f the
  // target's world rotation is its driver's times `align`. The bone runs to a driven child
  // (the spine from the hips, the neck from the chest); the hips and the chest also line
  // up their left and right children, which fixes their roll. A leaf turns as its parent.
  std::vector<Quat> align(target_count, Quat::Identity());
  for (int j = 0; j < ts.size(); ++j) {
    const int parent = ts[j].parent;
    if (parent >= 0) align[static_cast<std::size_t>(j)] = align[static_cast<std::size_t>(parent)];
    if (!driven(j)) continue;
    const int r = rig_of[static_cast<std::size_t>(j)];
    int child = r == hips ? target_of(spine) : r == spine1 ? target_of(neck1) : -1;
    if (!driven(child)) {
      child = -1;
      for (int c : ts.children(j))
        if (driven(c) && child < 0) child = c;
    }
    if (child < 0) continue;
    const Vec3 ds = rest_source(child) - rest_source(j), dt = rest_target(child) - rest_target(j);
    if (ds.norm() < 1e-12 || dt.norm() < 1e-12) continue;
    const int left = target_of(r == hips ? left_up_leg : r == spine1 ? left_arm : -1);
    const int right = target_of(r == hips ? right_up_leg : r == spine1 ? right_arm : -1);
    if ((r == hips || r == spine1) && driven(left) && driven(right))
      align[static_cast<std::size_t>(j)] =
          frame_alignment(dt, rest_target(left) - rest_target(right), ds, rest_source(left) - rest_source(right));
    else
      align[static_cast<std::size_t>(j)] = Quat::FromTwoVectors(dt, ds).normalized();
  }

  double scale = 1.0;
  const int lu = target_of(left_up_leg), ll = target_of(left_leg), lf = target_of(left_foot);
  if (settings.scale_root && lu >= 0 && ll >= 0 && lf >= 0) {
    auto leg = [&](auto point) { return (point(ll) - point(lu)).norm() + (point(lf) - point(ll)).norm(); };
    const double s = leg(rest_source), t = leg(rest_target);
    if (s > 1e-12 && t > 1e-12) scale = t / s;
  }
  const int target_hips = pair[hips]->second.joint, source_hips = pair[hips]->first.joint;

  Clip out;
  out.skeleton = ts;
  out.metadata = source.metadata;
  out.metadata.metres_per_unit = character.metadata.metres_per_unit;
  out.metadata.unit_name = character.metadata.unit_name;
  out.metadata.unit_guessed = character.metadata.unit_guessed;
  out.metadata.up = character.metadata.up;
  std::vector<int> translated = character.motion.translated_joints();
  if (std::find(translated.begin(), translated.end(), target_hips) == translated.end()) {
    translated.push_back(target_hips);
    std::sort(translated.begin(), translated.end());
    add_translation_channels(out.skeleton[target_hips]);
  }
  const int frames = source.motion.frame_count();
  out.motion = Motion(frames, ts.size(), source.motion.frame_rate, translated);
  std::vector<Quat> source_world(static_cast<std::size_t>(ss.size())), target_world(static_cast<std::size_t>(ts.size()));
  std::vector<Vec3> source_position(static_cast<std::size_t>(ss.size())), target_position(static_cast<std::size_t>(ts.size()));
  for (int f = 0; f < frames; ++f) {
    world_pose(ss, source.motion, f, source_world, source_position);
    for (int j = 0; j < ts.size(); ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const int parent = ts[j].parent;
      const Quat parent_world = parent < 0 ? Quat::Identity() : target_world[static_cast<std::size_t>(parent)];
      const Vec3 parent_position = parent < 0 ? Vec3::Zero() : target_position[static_cast<std::size_t>(parent)];
      // An End Site has no rotation of its own: it turns with its joint.
      target_world[jj] = driven(j) ? Quat(source_world[static_cast<std::size_t>(driver[jj].joint)] * align[jj]).normalized() : parent_world;
      out.motion.rotation(f, j) = (parent_world.conjugate() * target_world[jj]).normalized();
      Vec3 local = ts[j].offset;
      if (j == target_hips) {
        const Vec3 wanted = source_position[static_cast<std::size_t>(source_hips)] * (sm * scale / tm);
        local = parent_world.conjugate() * (wanted - parent_position);
      }
      const int track = out.motion.track_of(j);
      if (track >= 0) out.motion.translation(f, track) = local;
      target_position[jj] = parent_position + parent_world * local;
    }
  }

  if (report) {
    *report = {};
    report->root_scale = scale;
    std::vector<bool> used(static_cast<std::size_t>(ss.size()), false);
    for (int j = 0; j < ts.size(); ++j) {
      const JointSource& s = driver[static_cast<std::size_t>(j)];
      if (s.joint < 0) {
        report->unmapped_target.push_back(ts[j].name);
        continue;
      }
      report->pairs.emplace_back(ts[j].name, ss[s.joint].name + (s.end_site ? "@end" : ""));
      used[static_cast<std::size_t>(s.joint)] = used[static_cast<std::size_t>(s.joint)] || !s.end_site;
    }
    for (int j = 0; j < ss.size(); ++j)
      if (!used[static_cast<std::size_t>(j)]) report->dropped_source.push_back(ss[j].name);
  }
  return out;
}

}  // namespace mtk
