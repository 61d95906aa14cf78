#include <mtk/error.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/key_reduction.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace mtk {

std::size_t KeyReduction::kept() const {
  std::size_t n = 0;
  for (const auto& k : rotation_keys) n += k.size();
  for (const auto& k : translation_keys) n += k.size();
  return n;
}

namespace {

// Kept frames of one track of `frames`: a key at the first and last frame, and in between
// as few as keep every frame's error (error(a, b, f): of frame f interpolated between keys
// a and b) within the bound. From each key the next is found by doubling the span while it
// holds, then bisecting: O(span log span) per key, so a long smooth track costs no more
// than a short busy one.
std::vector<int> reduce_track(int frames, const std::function<bool(int, int)>& holds) {
  std::vector<int> keys = {0};
  if (frames <= 1) return keys;
  int a = 0;
  while (a < frames - 1) {
    int good = a + 1, step = 2;
    while (good < frames - 1) {
      const int next = std::min(frames - 1, a + step);
      if (!holds(a, next)) break;
      good = next;
      step *= 2;
    }
    if (good < frames - 1) {
      // good holds, a + step (or the end) does not: bisect between them.
      int bad = std::min(frames - 1, a + step);
      while (bad - good > 1) {
        const int mid = (good + bad) / 2;
        (holds(a, mid) ? good : bad) = mid;
      }
    }
    keys.push_back(good);
    a = good;
  }
  return keys;
}

double angle_between(const Quat& a, const Quat& b) { return 2 * std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))); }

}  // namespace

std::vector<OptionSpec> key_reduction_options() {
  return {{"keys",
           OptionType::choice,
           "all",
           "all: a key per joint per frame; reduce: only the keys that keep every joint within --opt tolerance of the clip at "
           "every frame",
           {"all", "reduce"}},
          {"tolerance", OptionType::number, "0.001", "with keys=reduce: the largest world-position error allowed, metres", {}, 1e-6, 10}};
}

double key_reduction_tolerance(const Options& options) { return options.get("keys") == "reduce" ? options.get_number("tolerance") : 0.0; }

Motion expand_keys(const Motion& motion, const KeyReduction& keys, const RotationBetween& given) {
  const RotationBetween between = given ? given : [&](int j, int a, int b, int f) {
    return motion.rotation(a, j).slerp(static_cast<double>(f - a) / (b - a), motion.rotation(b, j));
  };
  Motion out = motion;
  const int joints = motion.joint_count();
  for (int j = 0; j < joints; ++j) {
    const auto& k = keys.rotation_keys[static_cast<std::size_t>(j)];
    for (std::size_t i = 0; i + 1 < k.size(); ++i)
      for (int f = k[i] + 1; f < k[i + 1]; ++f) out.rotation(f, j) = between(j, k[i], k[i + 1], f);
  }
  for (std::size_t t = 0; t < motion.translated_joints().size(); ++t) {
    const auto& k = keys.translation_keys[t];
    const int track = static_cast<int>(t);
    for (std::size_t i = 0; i + 1 < k.size(); ++i)
      for (int f = k[i] + 1; f < k[i + 1]; ++f) {
        const double u = static_cast<double>(f - k[i]) / (k[i + 1] - k[i]);
        out.translation(f, track) = (1 - u) * motion.translation(k[i], track) + u * motion.translation(k[i + 1], track);
      }
  }
  return out;
}

KeyReduction reduce_keys(const Skeleton& skeleton, const Motion& motion, double tolerance, const RotationBetween& given) {
  const RotationBetween between = given ? given : [&](int j, int a, int b, int f) {
    return motion.rotation(a, j).slerp(static_cast<double>(f - a) / (b - a), motion.rotation(b, j));
  };
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw Error(ErrorCode::usage, "the key reduction tolerance must be a positive distance (got " + std::to_string(tolerance) + ")");
  const int frames = motion.frame_count(), joints = skeleton.size();
  if (motion.joint_count() != joints) throw Error(ErrorCode::internal, "the motion does not fit the skeleton");
  const std::vector<int>& translated = motion.translated_joints();
  std::vector<int> track_of(static_cast<std::size_t>(joints), -1);
  for (std::size_t t = 0; t < translated.size(); ++t) track_of[static_cast<std::size_t>(translated[t])] = static_cast<int>(t);

  // How far each joint's descendants reach from it (bone lengths summed down the longest
  // chain: no pose puts them further), and how many animated tracks the deepest chain
  // through it holds: errors along a chain add up, so each track gets an equal share.
  std::vector<double> bone(static_cast<std::size_t>(joints)), reach(static_cast<std::size_t>(joints), 0.0);
  for (int j = 0; j < joints; ++j) {
    double length = skeleton[j].offset.norm();
    if (track_of[static_cast<std::size_t>(j)] >= 0 && skeleton[j].parent >= 0)
      for (int f = 0; f < frames; ++f) length = std::max(length, motion.translation(f, track_of[static_cast<std::size_t>(j)]).norm());
    bone[static_cast<std::size_t>(j)] = length;
    if (skeleton[j].end_site) reach[static_cast<std::size_t>(j)] = skeleton[j].end_site->norm();
  }
  std::vector<int> depth(static_cast<std::size_t>(joints), 0), below(static_cast<std::size_t>(joints), 0);
  for (int j = 0; j < joints; ++j) {  // parents come before their children
    const int p = skeleton[j].parent;
    depth[static_cast<std::size_t>(j)] =
        (p < 0 ? 0 : depth[static_cast<std::size_t>(p)]) + 1 + (track_of[static_cast<std::size_t>(j)] >= 0);
  }
  for (int j = joints - 1; j >= 0; --j) {
    below[static_cast<std::size_t>(j)] = std::max(below[static_cast<std::size_t>(j)], depth[static_cast<std::size_t>(j)]);
    const int p = skeleton[j].parent;
    if (p < 0) continue;
    reach[static_cast<std::size_t>(p)] =
        std::max(reach[static_cast<std::size_t>(p)], bone[static_cast<std::size_t>(j)] + reach[static_cast<std::size_t>(j)]);
    below[static_cast<std::size_t>(p)] = std::max(below[static_cast<std::size_t>(p)], below[static_cast<std::size_t>(j)]);
  }
  const std::vector<Vec3> exact = world_positions(skeleton, motion, 0, frames);

  // The equal shares bound the error far from above (a chain's errors rarely line up, and
  // the reach is the farthest descendant's): the shares are doubled while the checked
  // result stays within the tolerance, and halved from 1 while it does not.
  auto attempt = [&](double share) {
    KeyReduction out;
    out.rotation_keys.assign(static_cast<std::size_t>(joints), {});
    out.translation_keys.assign(translated.size(), {});
    for (int j = 0; j < joints; ++j) {
      const double allowed = share * tolerance / std::max(1, below[static_cast<std::size_t>(j)]);
      const double lever = reach[static_cast<std::size_t>(j)];
      // A rotation moving no joint below it (a leaf without an end site) needs its ends alone.
      const double angle = lever > 0 ? allowed / lever : HUGE_VAL;
      out.rotation_keys[static_cast<std::size_t>(j)] = reduce_track(frames, [&](int a, int b) {
        for (int f = a + 1; f < b; ++f)
          if (angle_between(motion.rotation(f, j), between(j, a, b, f)) > angle) return false;
        return true;
      });
      const int t = track_of[static_cast<std::size_t>(j)];
      if (t < 0) continue;
      out.translation_keys[static_cast<std::size_t>(t)] = reduce_track(frames, [&](int a, int b) {
        for (int f = a + 1; f < b; ++f) {
          const double u = static_cast<double>(f - a) / (b - a);
          if (((1 - u) * motion.translation(a, t) + u * motion.translation(b, t) - motion.translation(f, t)).norm() > allowed) return false;
        }
        return true;
      });
    }
    // The bound is checked on the result, by forward kinematics at every frame.
    const std::vector<Vec3> rebuilt = world_positions(skeleton, expand_keys(motion, out, between), 0, frames);
    out.max_error = 0;
    for (std::size_t i = 0; i < exact.size(); ++i) out.max_error = std::max(out.max_error, (rebuilt[i] - exact[i]).norm());
    return out;
  };
  KeyReduction best = attempt(1.0);
  if (best.max_error <= tolerance) {
    for (double share = 2; share <= 16; share *= 2) {
      KeyReduction wider = attempt(share);
      if (wider.max_error > tolerance) break;
      best = std::move(wider);
    }
    return best;
  }
  for (double share = 0.5; share > 1e-3; share /= 2) {
    best = attempt(share);
    if (best.max_error <= tolerance) return best;
  }
  // Never reached in practice (each halving tightens every track); keep every key.
  KeyReduction out = std::move(best);
  for (auto& k : out.rotation_keys) {
    k.resize(static_cast<std::size_t>(frames));
    for (int f = 0; f < frames; ++f) k[static_cast<std::size_t>(f)] = f;
  }
  for (auto& k : out.translation_keys) {
    k.resize(static_cast<std::size_t>(frames));
    for (int f = 0; f < frames; ++f) k[static_cast<std::size_t>(f)] = f;
  }
  out.max_error = 0;
  return out;
}

}  // namespace mtk
