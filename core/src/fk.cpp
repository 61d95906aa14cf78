#include <mtk/error.hpp>
#include <mtk/fk.hpp>

#include <algorithm>
#include <cmath>

namespace mtk {

Vec3 local_translation(const Skeleton& skeleton, const Motion& motion, int frame, int joint) {
  int track = motion.track_of(joint);
  return track < 0 ? skeleton[joint].offset : motion.translation(frame, track);
}

namespace {

// Fills per-joint local translations for one frame without per-joint searches.
void frame_translations(const Skeleton& skeleton, const Motion& motion, int frame, std::span<Vec3> out) {
  for (int j = 0; j < skeleton.size(); ++j) out[static_cast<std::size_t>(j)] = skeleton[j].offset;
  const auto& tracks = motion.translated_joints();
  for (std::size_t t = 0; t < tracks.size(); ++t) out[static_cast<std::size_t>(tracks[t])] = motion.translation(frame, static_cast<int>(t));
}

}  // namespace

void world_pose(const Skeleton& skeleton, const Motion& motion, int frame, std::span<Quat> rotations, std::span<Vec3> positions) {
  frame_translations(skeleton, motion, frame, positions);
  std::span<const Quat> local = motion.frame_rotations(frame);
  for (int j = 0; j < skeleton.size(); ++j) {
    const auto u = static_cast<std::size_t>(j);
    int p = skeleton[j].parent;
    if (p < 0) {
      rotations[u] = local[u];
      // positions[u] already holds the root's local translation
    } else {
      const auto pu = static_cast<std::size_t>(p);
      positions[u] = positions[pu] + rotations[pu] * positions[u];
      rotations[u] = rotations[pu] * local[u];
    }
  }
}

std::vector<Vec3> world_positions(const Skeleton& skeleton, const Motion& motion, int begin, int end) {
  const auto joints = static_cast<std::size_t>(skeleton.size());
  std::vector<Vec3> out(static_cast<std::size_t>(end - begin) * joints);
  std::vector<Quat> rotations(joints);
  for (int f = begin; f < end; ++f)
    world_pose(skeleton, motion, f, rotations, std::span<Vec3>(out.data() + static_cast<std::size_t>(f - begin) * joints, joints));
  return out;
}

std::vector<Vec3> world_end_sites(const Skeleton& skeleton, const Motion& motion, int begin, int end) {
  const auto joints = static_cast<std::size_t>(skeleton.size());
  std::vector<int> tips;
  for (int j = 0; j < skeleton.size(); ++j)
    if (skeleton[j].end_site) tips.push_back(j);
  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(end - begin) * tips.size());
  std::vector<Quat> rotations(joints);
  std::vector<Vec3> positions(joints);
  for (int f = begin; f < end; ++f) {
    world_pose(skeleton, motion, f, rotations, positions);
    for (int j : tips) {
      const auto u = static_cast<std::size_t>(j);
      out.push_back(positions[u] + rotations[u] * *skeleton[j].end_site);
    }
  }
  return out;
}

std::vector<Vec3> rest_positions(const Skeleton& skeleton) {
  std::vector<Vec3> out(static_cast<std::size_t>(skeleton.size()));
  for (int j = 0; j < skeleton.size(); ++j) {
    int p = skeleton[j].parent;
    out[static_cast<std::size_t>(j)] = (p < 0 ? Vec3::Zero() : out[static_cast<std::size_t>(p)]) + skeleton[j].offset;
  }
  return out;
}

Bounds world_bounds(const Clip& clip) {
  Bounds b;
  const auto joints = static_cast<std::size_t>(clip.skeleton.size());
  std::vector<Quat> rotations(joints);
  std::vector<Vec3> positions(joints);
  for (int f = 0; f < clip.motion.frame_count(); ++f) {
    world_pose(clip.skeleton, clip.motion, f, rotations, positions);
    for (const Vec3& p : positions) b.add(p);
  }
  for (const Vec3& p : clip.markers.positions)
    if (!std::isnan(p.x())) b.add(p);
  return b;
}

double rest_height(const Skeleton& skeleton, UpAxis up) {
  std::vector<Vec3> rest = rest_positions(skeleton);
  Bounds b;
  for (int j = 0; j < skeleton.size(); ++j) {
    const Vec3& p = rest[static_cast<std::size_t>(j)];
    b.add(p);
    if (skeleton[j].end_site) b.add(p + *skeleton[j].end_site);
  }
  if (b.empty()) return 0.0;
  double h = b.size()[up == UpAxis::y ? 1 : 2];
  return h > 0 ? h : b.size().norm();
}

double standing_height(const Clip& clip) {
  const Skeleton& skeleton = clip.skeleton;
  const double rest = rest_height(skeleton, clip.metadata.up);
  const int frames = clip.motion.frame_count();
  if (frames == 0 || clip.motion.joint_count() != skeleton.size()) return rest;
  const int axis = clip.metadata.up == UpAxis::y ? 1 : 2;
  const int samples = std::min(frames, 15);
  std::vector<double> heights;
  std::vector<Quat> rotations(static_cast<std::size_t>(skeleton.size()));
  std::vector<Vec3> positions(static_cast<std::size_t>(skeleton.size()));
  for (int s = 0; s < samples; ++s) {
    const int f = samples == 1 ? 0 : static_cast<int>(static_cast<long long>(s) * (frames - 1) / (samples - 1));
    world_pose(skeleton, clip.motion, f, rotations, positions);
    Bounds b;
    for (int j = 0; j < skeleton.size(); ++j) {
      b.add(positions[static_cast<std::size_t>(j)]);
      if (skeleton[j].end_site)
        b.add(positions[static_cast<std::size_t>(j)] + rotations[static_cast<std::size_t>(j)] * *skeleton[j].end_site);
    }
    heights.push_back(b.size()[axis]);
  }
  std::nth_element(heights.begin(), heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 2), heights.end());
  return std::max(rest, heights[heights.size() / 2]);
}

WorldError world_position_error(const Clip& a, const Clip& b) {
  if (a.motion.frame_count() != b.motion.frame_count())
    throw Error(ErrorCode::usage, "cannot compare clips of " + std::to_string(a.motion.frame_count()) + " and " +
                                      std::to_string(b.motion.frame_count()) + " frames");
  std::vector<std::pair<int, int>> pairs;
  for (int j = 0; j < a.skeleton.size(); ++j) {
    int k = b.skeleton.find(a.skeleton[j].name);
    if (k >= 0) pairs.emplace_back(j, k);
  }
  WorldError error;
  error.compared_joints = static_cast<int>(pairs.size());
  std::vector<Quat> ra(static_cast<std::size_t>(a.skeleton.size())), rb(static_cast<std::size_t>(b.skeleton.size()));
  std::vector<Vec3> pa(ra.size()), pb(rb.size());
  double sum = 0;
  long count = 0;
  for (int f = 0; f < a.motion.frame_count(); ++f) {
    world_pose(a.skeleton, a.motion, f, ra, pa);
    world_pose(b.skeleton, b.motion, f, rb, pb);
    for (auto [j, k] : pairs) {
      double d = (pa[static_cast<std::size_t>(j)] - pb[static_cast<std::size_t>(k)]).norm();
      sum += d;
      ++count;
      if (d > error.max || error.frame < 0) {
        error.max = d;
        error.frame = f;
        error.joint = a.skeleton[j].name;
      }
    }
  }
  error.mean = count ? sum / static_cast<double>(count) : 0.0;
  return error;
}

}  // namespace mtk
