#include "channels.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/contacts.hpp>
#include <mtk/ops/feature_rig.hpp>
#include <mtk/ops/frame_of_reference.hpp>
#include <mtk/ops/retarget.hpp>
#include <mtk/threads.hpp>

#include <algorithm>
#include <cmath>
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

// Whether `ancestor` is on the way from `joint` to its root.
bool descends_from(const Skeleton& skeleton, int joint, int ancestor) {
  for (int j = skeleton[joint].parent; j >= 0; j = skeleton[j].parent)
    if (j == ancestor) return true;
  return false;
}

// A leg of the character, and where the source's contacts of its ankle and toe are.
struct PlantedLeg {
  int upper = -1, lower = -1, foot = -1, toe = -1;  // character joints; toe -1 if unmapped
  int foot_contact = -1, toe_contact = -1;          // columns of the source's contacts, -1 if none
};

// Per frame, the step that puts a planted foot where it should stand: while the source's
// toe is planted the character's toe, else while the ankle is planted the ankle, stays at
// its mean position over that contact plus, when `follow` holds the source's track of that
// joint (scaled to the character), the source's own drift about its mean, and at the
// height `toe_heights` / `foot_heights` give for the frame; between contacts
// the step fades out over `blend` frames (or runs straight from one contact's step to the
// next's when the gap is shorter), so the IK pass never pops.
std::vector<Vec3> plant_steps(const std::vector<Vec3>& foot_track, const std::vector<Vec3>& toe_track, const PlantedLeg& leg,
                              const Contacts& contacts, const std::vector<std::vector<Vec3>>& follow, const Vec3& up, int blend,
                              const std::vector<double>& foot_heights, const std::vector<double>& toe_heights) {
  const int frames = static_cast<int>(foot_track.size());
  std::vector<Vec3> step(static_cast<std::size_t>(frames), Vec3::Zero());
  std::vector<bool> pinned(static_cast<std::size_t>(frames), false);
  auto flat = [&](const Vec3& v) { return Vec3(v - up * v.dot(up)); };
  auto pin = [&](const std::vector<Vec3>& track, int column, const std::vector<double>& heights) {
    if (track.empty() || column < 0) return;
    const auto c = static_cast<std::size_t>(column);
    const bool drift = !follow.empty();
    for (int a = 0; a < frames;) {
      if (!contacts.at(a, c)) {
        ++a;
        continue;
      }
      int b = a;
      Vec3 mean = Vec3::Zero(), source_mean = Vec3::Zero();
      for (; b < frames && contacts.at(b, c); ++b) {
        mean += flat(track[static_cast<std::size_t>(b)]);
        if (drift) source_mean += flat(follow[c][static_cast<std::size_t>(b)]);
      }
      mean /= b - a;
      source_mean /= b - a;
      for (int f = a; f < b; ++f)
        if (!pinned[static_cast<std::size_t>(f)]) {
          const Vec3 goal = drift ? Vec3(mean + flat(follow[c][static_cast<std::size_t>(f)]) - source_mean) : mean;
          const Vec3& at = track[static_cast<std::size_t>(f)];
          step[static_cast<std::size_t>(f)] = goal - flat(at) + up * (heights[static_cast<std::size_t>(f)] - at.dot(up));
          pinned[static_cast<std::size_t>(f)] = true;
        }
      a = b;
    }
  };
  pin(toe_track, leg.toe_contact, toe_heights);
  pin(foot_track, leg.foot_contact, foot_heights);
  int previous = -1;
  for (int f = 0; f < frames; ++f) {
    if (pinned[static_cast<std::size_t>(f)]) {
      previous = f;
      continue;
    }
    int next = f;
    while (next < frames && !pinned[static_cast<std::size_t>(next)]) ++next;
    for (int g = f; g < next; ++g) {
      Vec3 s = Vec3::Zero();
      if (previous >= 0 && next < frames && next - previous <= 2 * blend) {
        const double t = static_cast<double>(g - previous) / (next - previous);
        s = (1 - t) * step[static_cast<std::size_t>(previous)] + t * step[static_cast<std::size_t>(next)];
      } else {
        if (previous >= 0) s += step[static_cast<std::size_t>(previous)] * std::max(0.0, 1.0 - static_cast<double>(g - previous) / blend);
        if (next < frames) s += step[static_cast<std::size_t>(next)] * std::max(0.0, 1.0 - static_cast<double>(next - g) / blend);
      }
      step[static_cast<std::size_t>(g)] = s;
    }
    f = next - 1;
  }
  return step;
}

// What the IK pass needs of a leg, recorded per frame by the main pass: the world rotations
// and positions along its chain (the thigh down to the foot), the rotation of the thigh's
// parent, the toe's position, and the knee's bend axis.
struct LegFrames {
  std::vector<int> chain;              // joints from the thigh (upper) to the foot, top down
  std::vector<Quat> rotations;         // frames x chain
  std::vector<Vec3> positions;         // frames x chain
  std::vector<Quat> parent_rotations;  // frames
  std::vector<Vec3> foot, toe;         // frames (toe empty when not mapped)
};

// The knee's bend axis per frame: the normal of the hip-knee-ankle plane, carried over from
// the nearest frame where the leg is not straight.
std::vector<Vec3> bend_axes(const LegFrames& leg, std::size_t lower_index) {
  const std::size_t n = leg.chain.size(), frames = leg.parent_rotations.size();
  std::vector<Vec3> axes(frames, Vec3::Zero());
  std::vector<bool> known(frames, false);
  for (std::size_t f = 0; f < frames; ++f) {
    const Vec3 &hip = leg.positions[f * n], &knee = leg.positions[f * n + lower_index], &ankle = leg.positions[f * n + n - 1];
    const Vec3 axis = (hip - knee).cross(ankle - knee);
    if (axis.norm() > 1e-9 * (hip - knee).norm() * (ankle - knee).norm() && axis.norm() > 0) axes[f] = axis.normalized(), known[f] = true;
  }
  for (std::size_t f = 1; f < frames; ++f)
    if (!known[f] && known[f - 1]) axes[f] = axes[f - 1], known[f] = true;
  for (std::size_t f = frames - 1; f-- > 0;)
    if (!known[f] && known[f + 1]) axes[f] = axes[f + 1], known[f] = true;
  return axes;
}

// Two-bone IK on one frame: turns the knee in the leg's plane so the hip-ankle distance is
// right, then the thigh about the hip so the ankle lands on `ankle_goal`; the foot keeps its
// world rotation. Rewrites the motion's local rotations along the chain.
void reach_with_leg(Motion& motion, int frame, const LegFrames& leg, std::size_t lower_index, const Vec3& bend, const Vec3& ankle_goal) {
  const std::size_t n = leg.chain.size(), base = static_cast<std::size_t>(frame) * n;
  const Vec3 &hip = leg.positions[base], &knee = leg.positions[base + lower_index], &ankle = leg.positions[base + n - 1];
  const double l1 = (knee - hip).norm(), l2 = (ankle - knee).norm();
  if (l1 < 1e-12 || l2 < 1e-12 || bend.isZero()) return;
  const double reach = std::clamp((ankle_goal - hip).norm(), std::abs(l1 - l2) + 1e-9 * (l1 + l2), (l1 + l2) * (1 - 1e-9));
  const double now = std::acos(std::clamp((hip - knee).normalized().dot((ankle - knee).normalized()), -1.0, 1.0));
  const double wanted = std::acos(std::clamp((l1 * l1 + l2 * l2 - reach * reach) / (2 * l1 * l2), -1.0, 1.0));
  const Quat knee_turn(Eigen::AngleAxisd(wanted - now, bend));
  const Vec3 moved_ankle = knee + knee_turn * (ankle - knee);
  // The shortest turn from one direction to the other, (1 + a.b, a x b) normalised: the
  // closed form for the small turns planting makes, Eigen's general one near a half turn.
  const Vec3 from = (moved_ankle - hip).normalized(), to = (ankle_goal - hip).normalized();
  const double w = 1 + from.dot(to);
  const Vec3 v = from.cross(to);
  const Quat hip_turn = w > 1e-6 ? Quat(w, v.x(), v.y(), v.z()).normalized() : Quat::FromTwoVectors(from, to);
  // Joints above the knee turn with the hip, from the knee on with both, the foot not at all.
  Quat parent_world = leg.parent_rotations[static_cast<std::size_t>(frame)];
  for (std::size_t i = 0; i < n; ++i) {
    const Quat& world = leg.rotations[base + i];
    const Quat turned = i + 1 == n ? world : i >= lower_index ? Quat(hip_turn * knee_turn * world) : Quat(hip_turn * world);
    motion.rotation(frame, leg.chain[i]) = (parent_world.conjugate() * turned).normalized();
    parent_world = turned;
  }
}

}  // namespace

Clip retarget_to_character(const Clip& source_clip, const Clip& character, const CharacterSettings& settings, CharacterReport* report) {
  // The source in the character's up axis; copied only when that differs.
  std::optional<Clip> turned_source;
  if (source_clip.metadata.up != character.metadata.up) turned_source = to_up_axis(source_clip, character.metadata.up);
  const Clip& source = turned_source ? *turned_source : source_clip;
  const Skeleton& ss = source.skeleton;
  const Skeleton& ts = character.skeleton;
  std::string source_how, target_how;
  JointMap source_map, target_map;
  auto rig_sources = [&](const Clip& clip, const std::string& which, std::string* how, JointMap& map) {
    std::map<std::string, std::string> by_rig;
    map = joint_map(clip, which, how);
    for (const auto& [rig, name] : map) by_rig[rig] = name;
    return by_rig;
  };
  const auto source_names = rig_sources(source, settings.source_map, &source_how, source_map);
  std::map<std::string, std::string> target_names;
  try {
    target_names = rig_sources(character, settings.target_map, &target_how, target_map);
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
  // A joint above the hips that nothing drives (a root bone: Bandai Namco's joint_Root,
  // iClone's RL_BoneRoot) carries the hips' path on the ground at its own height, as
  // engines' root motion expects, instead of staying behind at the origin; the hips move
  // relative to it.
  int trajectory = -1;
  for (int j = ts[target_hips].parent; j >= 0; j = ts[j].parent) trajectory = j;
  if (trajectory >= 0 && driven(trajectory)) trajectory = -1;
  std::vector<int> translated = character.motion.translated_joints();
  for (int j : {target_hips, trajectory})
    if (j >= 0 && std::find(translated.begin(), translated.end(), j) == translated.end()) {
      translated.push_back(j);
      std::sort(translated.begin(), translated.end());
      add_translation_channels(out.skeleton[j]);
    }
  const Vec3 up = character.metadata.up == UpAxis::z ? Vec3::UnitZ() : Vec3::UnitY();
  const int frames = source.motion.frame_count();
  out.motion = Motion(frames, ts.size(), source.motion.frame_rate, translated);

  // The legs to plant, what the source's contacts are detected on, and what the main pass
  // records for them.
  const bool planting = settings.plant_feet != FootPlanting::off && frames > 1;
  ContactSettings contact_settings;
  std::vector<JointSource> contact_sources;
  std::vector<PlantedLeg> legs;
  if (planting) {
    auto column = [&](int r) {
      if (!has(r)) return -1;
      contact_settings.joints.push_back(source_names.at(names[static_cast<std::size_t>(r)]));
      contact_sources.push_back(pair[static_cast<std::size_t>(r)]->first);
      return static_cast<int>(contact_settings.joints.size()) - 1;
    };
    for (const auto& [upper, lower, foot, toe] : {std::array<int, 4>{left_up_leg, left_leg, left_foot, left_toe},
                                                  std::array<int, 4>{right_up_leg, right_leg, right_foot, right_toe}}) {
      PlantedLeg leg{target_of(upper), target_of(lower), target_of(foot), target_of(toe)};
      if (leg.upper < 0 || leg.lower < 0 || leg.foot < 0 || !descends_from(ts, leg.lower, leg.upper) ||
          !descends_from(ts, leg.foot, leg.lower))
        continue;
      leg.foot_contact = column(foot);
      leg.toe_contact = leg.toe >= 0 ? column(toe) : -1;
      legs.push_back(leg);
    }
  }
  const auto frame_count = static_cast<std::size_t>(frames);
  std::vector<LegFrames> leg_frames(legs.size());
  std::vector<std::size_t> lower_index(legs.size());
  for (std::size_t l = 0; l < legs.size(); ++l) {
    LegFrames& lf = leg_frames[l];
    for (int j = legs[l].foot; j >= 0 && j != ts[legs[l].upper].parent; j = ts[j].parent) lf.chain.push_back(j);
    std::reverse(lf.chain.begin(), lf.chain.end());
    lower_index[l] = static_cast<std::size_t>(std::find(lf.chain.begin(), lf.chain.end(), legs[l].lower) - lf.chain.begin());
    lf.rotations.resize(frame_count * lf.chain.size());
    lf.positions.resize(frame_count * lf.chain.size());
    lf.parent_rotations.resize(frame_count);
    lf.foot.resize(frame_count);
    if (legs[l].toe >= 0) lf.toe.resize(frame_count);
  }
  // The source's tracks of the contact joints (frames x contact joints, metres), for the
  // contacts and for follow.
  std::vector<Vec3> contact_tracks(planting ? frame_count * contact_sources.size() : 0);

  // World positions the pass needs: the hips' (for their translation), the planted legs'
  // (thigh to toe) and the translated joints', and so their ancestors'; the rest would be
  // computed for nothing.
  std::vector<bool> needs_position(static_cast<std::size_t>(ts.size()), false);
  auto need = [&](int joint) {
    for (int j = joint; j >= 0 && !needs_position[static_cast<std::size_t>(j)]; j = ts[j].parent)
      needs_position[static_cast<std::size_t>(j)] = true;
  };
  need(target_hips);
  for (const PlantedLeg& leg : legs) need(leg.toe >= 0 ? leg.toe : leg.foot), need(leg.foot);
  for (int j : translated) need(j);  // their translation tracks are written as they go

  std::vector<int> track_of(static_cast<std::size_t>(ts.size()));
  for (int j = 0; j < ts.size(); ++j) track_of[static_cast<std::size_t>(j)] = out.motion.track_of(j);

  // The main pass, frames split across threads (they pay off from some ten thousand
  // joint-frames on).
  const std::size_t parts = std::clamp<std::size_t>(frame_count * static_cast<std::size_t>(ts.size()) / 10000, 1, thread_budget());
  run_parts(parts, [&](std::size_t part) {
    const auto [begin, end] = part_range(frame_count, part, parts);
    std::vector<Quat> source_world(static_cast<std::size_t>(ss.size())), target_world(static_cast<std::size_t>(ts.size()));
    std::vector<Vec3> source_position(static_cast<std::size_t>(ss.size())), target_position(static_cast<std::size_t>(ts.size()));
    for (int f = begin; f < end; ++f) {
      world_pose(ss, source.motion, f, source_world, source_position);
      for (int j = 0; j < ts.size(); ++j) {
        const auto jj = static_cast<std::size_t>(j);
        const int parent = ts[j].parent;
        const Quat parent_world = parent < 0 ? Quat::Identity() : target_world[static_cast<std::size_t>(parent)];
        if (!driven(j)) {
          // Kept at rest (its local rotation stays the identity Motion starts with): it turns
          // with its parent.
          target_world[jj] = parent_world;
          if (!needs_position[jj]) continue;
        } else {
          target_world[jj] = source_world[static_cast<std::size_t>(driver[jj].joint)] * align[jj];
          out.motion.rotation(f, j) = (parent_world.conjugate() * target_world[jj]).normalized();
          if (!needs_position[jj]) continue;
        }
        const Vec3 parent_position = parent < 0 ? Vec3::Zero() : target_position[static_cast<std::size_t>(parent)];
        Vec3 local = ts[j].offset;
        if (j == target_hips || j == trajectory) {
          const Vec3 wanted = source_position[static_cast<std::size_t>(source_hips)] * (sm * scale / tm);
          if (j == trajectory)
            local = wanted - up * wanted.dot(up) + up * local.dot(up);  // a root: no parent
          else
            local = parent_world.conjugate() * (wanted - parent_position);
        }
        const int track = track_of[jj];
        if (track >= 0) out.motion.translation(f, track) = local;
        target_position[jj] = parent_position + parent_world * local;
      }
      const auto ff = static_cast<std::size_t>(f);
      for (std::size_t l = 0; l < legs.size(); ++l) {
        LegFrames& lf = leg_frames[l];
        const int parent = ts[legs[l].upper].parent;
        lf.parent_rotations[ff] = parent < 0 ? Quat::Identity() : target_world[static_cast<std::size_t>(parent)];
        for (std::size_t i = 0; i < lf.chain.size(); ++i) {
          lf.rotations[ff * lf.chain.size() + i] = target_world[static_cast<std::size_t>(lf.chain[i])];
          lf.positions[ff * lf.chain.size() + i] = target_position[static_cast<std::size_t>(lf.chain[i])];
        }
        lf.foot[ff] = target_position[static_cast<std::size_t>(legs[l].foot)];
        if (!lf.toe.empty()) lf.toe[ff] = target_position[static_cast<std::size_t>(legs[l].toe)];
      }
      if (!contact_tracks.empty())
        for (std::size_t k = 0; k < contact_sources.size(); ++k) {
          const JointSource& js = contact_sources[k];
          const auto j = static_cast<std::size_t>(js.joint);
          const Vec3 p = js.end_site ? Vec3(source_position[j] + source_world[j] * *ss[js.joint].end_site) : source_position[j];
          contact_tracks[ff * contact_sources.size() + k] = p * sm;
        }
    }
  });

  double ground_lift = 0;
  if (!legs.empty()) {
    Contacts contacts;
    contacts.joints = contact_settings.joints;
    contacts.flags = contact_flags(contact_tracks, contact_sources.size(), source.metadata.up, source.motion.frame_rate, contact_settings);
    // follow: the source's tracks in the character's units. Not scaled with the hips: a
    // planted foot drifts by as many centimetres as the source's, not more on a taller
    // character.
    std::vector<std::vector<Vec3>> follow;
    if (settings.plant_feet == FootPlanting::follow) {
      follow.assign(contact_sources.size(), std::vector<Vec3>(frame_count));
      for (std::size_t f = 0; f < frame_count; ++f)
        for (std::size_t k = 0; k < contact_sources.size(); ++k) follow[k][f] = contact_tracks[f * contact_sources.size() + k] / tm;
    }
    // The hips path, scaled by the legs' ratio, carries the feet wherever the source's
    // ankle height, scaled, puts them (a Mixamo character's toes hovered 7 cm over a CMU
    // walk in a quarter of its frames). A planted joint stands where the character's own
    // joint stands in contact (the median of its own motion's contacts; without them, its
    // rest pose's height above the floor it stands on), moved by the source joint's
    // clearance over its own median contact (in metres, as follow's drift): one lift of
    // the hips for the whole clip (it cannot pop), then each planted frame's height held by
    // the IK as its place is. Onto the source's own skeleton and motion nothing moves.
    const Vec3 source_up = source.metadata.up == UpAxis::z ? Vec3::UnitZ() : Vec3::UnitY();
    auto floor_of = [](const Skeleton& skeleton, const std::vector<Vec3>& rest, const Vec3& axis, bool& standing) {
      double lowest = INFINITY, highest = -INFINITY;
      for (int j = 0; j < skeleton.size(); ++j) {
        const Vec3& p = rest[static_cast<std::size_t>(j)];
        for (const Vec3& q : {p, skeleton[j].end_site ? Vec3(p + *skeleton[j].end_site) : p}) {
          lowest = std::min(lowest, q.dot(axis));
          highest = std::max(highest, q.dot(axis));
        }
      }
      // A rest pose standing on the ground plane keeps its joints' heights above it; one
      // hanging about its hips stands on its lowest point.
      standing = lowest >= -0.02 * (highest - lowest) && lowest <= 0.05 * (highest - lowest);
      return standing ? 0.0 : lowest;
    };
    const std::vector<Vec3> target_rest = rest_positions(ts), source_rest = rest_positions(ss);
    bool target_stands = false, source_stands = false;
    const double target_floor = floor_of(ts, target_rest, up, target_stands);
    const double source_floor = floor_of(ss, source_rest, source_up, source_stands);
    // The character's own motion, where it has enough of one to find contacts in.
    const int own_frames = character.motion.frame_count();
    std::vector<Vec3> own_positions;
    if (own_frames >= 8 && character.skeleton.size() == ts.size()) own_positions = world_positions(character);
    auto median = [](std::vector<double> values) {
      std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
      return values[values.size() / 2];
    };
    // Per leg, per frame: the height a planted toe and ankle should have (character units).
    auto goal_heights = [&](int joint, int column) {
      std::vector<double> heights(frame_count, 0.0);
      if (joint < 0 || column < 0) return heights;
      const auto c = static_cast<std::size_t>(column);
      std::vector<double> source_contact;
      for (std::size_t f = 0; f < frame_count; ++f)
        if (contacts.at(static_cast<int>(f), c)) source_contact.push_back(contact_tracks[f * contact_sources.size() + c].dot(source_up));
      if (source_contact.empty()) return heights;
      const double source_level = median(source_contact);  // metres
      double level = NAN;                                  // character units
      if (!own_positions.empty()) {
        std::vector<Vec3> track(static_cast<std::size_t>(own_frames));
        for (int f = 0; f < own_frames; ++f)
          track[static_cast<std::size_t>(f)] =
              own_positions[static_cast<std::size_t>(f) * static_cast<std::size_t>(ts.size()) + static_cast<std::size_t>(joint)] * tm;
        const auto own_flags = contact_flags(track, 1, character.metadata.up, character.motion.frame_rate);
        std::vector<double> own_contact;
        for (int f = 0; f < own_frames; ++f)
          if (own_flags[static_cast<std::size_t>(f)]) own_contact.push_back(track[static_cast<std::size_t>(f)].dot(up) / tm);
        if (own_contact.size() >= 4) level = median(own_contact);
      }
      if (std::isnan(level)) {
        const double standing = target_rest[static_cast<std::size_t>(joint)].dot(up) - target_floor;
        // A rest pose on the ground plane says where the joint stands; of one that hangs,
        // only the source's clearance over its own rest sole is known.
        const JointSource& js = contact_sources[c];
        const double source_standing = rest_point(ss, source_rest, js, sm).dot(source_up) - source_floor * sm;
        level = target_stands ? standing : standing + (source_level - source_standing) / tm;
      }
      for (std::size_t f = 0; f < frame_count; ++f)
        heights[f] = level + (contact_tracks[f * contact_sources.size() + c].dot(source_up) - source_level) / tm;
      return heights;
    };
    std::vector<std::vector<double>> toe_goals, foot_goals;
    std::vector<double> gaps;
    for (std::size_t l = 0; l < legs.size(); ++l) {
      toe_goals.push_back(goal_heights(legs[l].toe, legs[l].toe_contact));
      foot_goals.push_back(goal_heights(legs[l].foot, legs[l].foot_contact));
      for (int f = 0; f < frames; ++f) {
        const auto ff = static_cast<std::size_t>(f);
        if (legs[l].toe >= 0 && legs[l].toe_contact >= 0 && contacts.at(f, static_cast<std::size_t>(legs[l].toe_contact)))
          gaps.push_back(toe_goals[l][ff] - leg_frames[l].toe[ff].dot(up));
        else if (legs[l].foot_contact >= 0 && contacts.at(f, static_cast<std::size_t>(legs[l].foot_contact)))
          gaps.push_back(foot_goals[l][ff] - leg_frames[l].foot[ff].dot(up));
      }
    }
    const int hips_parent = ts[target_hips].parent;
    if (gaps.size() >= 2 && (hips_parent < 0 || !driven(hips_parent))) {
      ground_lift = median(gaps);
      // Heights before the lift, which moves everything after the IK.
      for (auto* goals : {&toe_goals, &foot_goals})
        for (auto& leg_goals : *goals)
          for (double& h : leg_goals) h -= ground_lift;
    }
    const int blend = std::max(1, static_cast<int>(std::lround(0.1 * out.motion.frame_rate)));
    std::vector<std::vector<Vec3>> steps, bends;
    for (std::size_t l = 0; l < legs.size(); ++l) {
      steps.push_back(
          plant_steps(leg_frames[l].foot, leg_frames[l].toe, legs[l], contacts, follow, up, blend, foot_goals[l], toe_goals[l]));
      bends.push_back(bend_axes(leg_frames[l], lower_index[l]));
    }
    run_parts(parts, [&](std::size_t part) {
      const auto [begin, end] = part_range(frame_count, part, parts);
      for (int f = begin; f < end; ++f)
        for (std::size_t l = 0; l < legs.size(); ++l) {
          const auto ff = static_cast<std::size_t>(f);
          if (steps[l][ff].squaredNorm() < 1e-24) continue;
          reach_with_leg(out.motion, f, leg_frames[l], lower_index[l], bends[l][ff], leg_frames[l].foot[ff] + steps[l][ff]);
        }
    });
    if (ground_lift != 0) {
      const int track = track_of[static_cast<std::size_t>(target_hips)];
      for (int f = 0; f < frames; ++f) out.motion.translation(f, track) += up * ground_lift;
    }
  }

  if (report) {
    *report = {};
    report->root_scale = scale;
    report->ground_lift = ground_lift;
    report->source_map = source_how;
    report->target_map = target_how;
    report->source_joint_map = source_map;
    report->target_joint_map = target_map;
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
