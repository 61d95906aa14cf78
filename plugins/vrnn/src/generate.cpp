#include "generate.hpp"

#include "actions.hpp"

#include "../model/batch.hpp"

#include <mtk/detail/parallel.hpp>
#include <mtk/fk.hpp>
#include <mtk/ops/contacts.hpp>
#include <mtk/signal.hpp>

#include <algorithm>
#include <limits>

namespace mtk::vrnn {

namespace {
// m/s: the fastest a foot joint near the floor moves and still counts as planted. Generated
// feet slide where real ones stand, so this is looser than a mocap contact label.
constexpr double lockable_speed = 2.0;
}  // namespace

int start_of(const Model& model, std::uint64_t seed, int sequence, const std::vector<int>& start_pool) {
  const int n = start_pool.empty() ? model.start_count() : static_cast<int>(start_pool.size());
  if (model.start_count() == 0) return -1;
  // A shuffle of the starts by the seed: sequences 0..n-1 of one seed all start
  // differently, and sequence i's start does not depend on how many are drawn.
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) order[static_cast<std::size_t>(k)] = k;
  Random rng(seed, stream_starts, 1);
  for (std::size_t k = order.size() - 1; k > 0; --k) std::swap(order[k], order[static_cast<std::size_t>(rng.next() % (k + 1))]);
  const int k = order[static_cast<std::size_t>(sequence % n)];
  return start_pool.empty() ? k : start_pool[static_cast<std::size_t>(k)];
}

int generation_blocks(int count) { return count <= 16 ? 1 : 2 * ((count + 47) / 48); }

Eigen::MatrixXd generate_features(const Model& model, int count, int frames, std::uint64_t seed, const std::vector<double>& prime,
                                  int prime_frames, double temperature, int threads, int first_sequence, double latent_correlation,
                                  const FrameFeed& feed, const std::vector<int>& start_pool, double action_guidance) {
  const Layout layout = model.layout();
  const Dims& d = layout.dims();
  Matrix<float> eps(count, static_cast<Eigen::Index>(frames) * d.z), row(1, static_cast<Eigen::Index>(frames) * d.z), out;
  for (int i = 0; i < count; ++i) {
    Random rng(seed, stream_generation_noise, static_cast<std::uint64_t>(first_sequence + i));  // sequence i's noise alone
    fill_normal(row, rng);
    if (latent_correlation > 0) {
      const float rho = static_cast<float>(latent_correlation),
                  rest = static_cast<float>(std::sqrt(1 - latent_correlation * latent_correlation));
      for (int t = 1; t < frames; ++t)
        for (int k = 0; k < d.z; ++k) {
          const Eigen::Index at = static_cast<Eigen::Index>(t) * d.z + k;
          row(0, at) = rho * row(0, at - d.z) + rest * row(0, at);
        }
    }
    eps.row(i) = row * static_cast<float>(temperature);
  }
  Matrix<float> starts;
  int steps = 0;
  if (!prime.empty() && prime_frames > 0) {
    steps = prime_frames;
    starts.resize(count, static_cast<Eigen::Index>(steps) * d.x);
    for (int t = 0; t < steps; ++t)
      for (int k = 0; k < d.x; ++k) {
        const double v = prime[static_cast<std::size_t>(t) * static_cast<std::size_t>(d.x) + static_cast<std::size_t>(k)];
        starts.col(static_cast<Eigen::Index>(t) * d.x + k)
            .setConstant(static_cast<float>((v - model.mean[static_cast<std::size_t>(k)]) / model.stdev[static_cast<std::size_t>(k)]));
      }
  } else if (model.start_count() > 0) {
    steps = model.start_frames;
    const Eigen::Index width = static_cast<Eigen::Index>(steps) * d.x;
    starts.resize(count, width);
    for (int i = 0; i < count; ++i)
      starts.row(i) = Eigen::Map<const RowVector<float>>(
          model.starts.data() +
              static_cast<std::size_t>(start_of(model, seed, first_sequence + i, start_pool)) * static_cast<std::size_t>(width),
          width);
  }
  // Blocks of sequences on the threads; the blocks do not depend on the thread count, so
  // neither does the output.
  out.resize(count, static_cast<Eigen::Index>(frames) * d.x);
  // Block k holds sequences [k count / blocks, (k + 1) count / blocks): sizes differ by one
  // at most and none is empty.
  const int blocks = generation_blocks(count);
  const bool guided = action_guidance > 0 && action_guidance != 1 && !model.actions.empty();  // 1: u + (c - u) is c
  const float guidance = static_cast<float>(action_guidance);
  const int action_columns = action_offset(model), predicted = d.x - d.inputs_only;
  const int parts = std::clamp(threads, 1, blocks);
  run_parts(static_cast<std::size_t>(parts), [&](std::size_t part) {
    for (int k = static_cast<int>(part); k < blocks; k += parts) {
      const int first = static_cast<int>(static_cast<long long>(k) * count / blocks);
      const int n = static_cast<int>(static_cast<long long>(k + 1) * count / blocks) - first;
      // Guided: rows n..2n-1 are the same sequences reading no action.
      const int rows = guided ? 2 * n : n;
      Generator<float> generator(layout, rows);
      Matrix<float> block_eps(rows, eps.cols()), block_out, block_starts;
      block_eps.topRows(n) = eps.middleRows(first, n);
      if (guided) block_eps.bottomRows(n) = eps.middleRows(first, n);
      if (steps > 0) {
        block_starts.resize(rows, starts.cols());
        block_starts.topRows(n) = starts.middleRows(first, n);
        if (guided) {
          block_starts.bottomRows(n) = starts.middleRows(first, n);
          for (int t = 0; t < steps; ++t)
            block_starts.block(n, static_cast<Eigen::Index>(t) * d.x + action_columns, n, static_cast<Eigen::Index>(model.actions.size()))
                .setZero();
        }
      }
      const std::function<void(int, Matrix<float>&)> block_feed = [&](int t, Matrix<float>& m) {
        if (guided)
          for (int r = 0; r < n; ++r) {
            auto asked = m.row(r).head(predicted);
            asked = m.row(r + n).head(predicted) + guidance * (asked - m.row(r + n).head(predicted));
          }
        if (feed)
          for (int r = 0; r < n; ++r) feed(first_sequence + first + r, t, m.row(r).data());
        if (guided)
          for (int r = 0; r < n; ++r) {
            m.row(r + n) = m.row(r);
            m.row(r + n).segment(action_columns, static_cast<Eigen::Index>(model.actions.size())).setZero();
          }
      };
      generator.run(model.params.data(), block_eps, frames, model.config.standard_first_prior, block_out,
                    steps > 0 ? &block_starts : nullptr, steps, feed || guided ? &block_feed : nullptr);
      out.middleRows(first, n) = block_out.topRows(n);
    }
  });
  // De-standardized, frame by frame of each sequence.
  Eigen::MatrixXd features(count, static_cast<Eigen::Index>(frames) * d.x);
  const Eigen::Map<const Eigen::ArrayXd> mean(model.mean.data(), d.x), stdev(model.stdev.data(), d.x);
  Eigen::ArrayXd frame(d.x);
  for (int i = 0; i < count; ++i)
    for (int t = 0; t < frames; ++t) {
      const Eigen::Index at = static_cast<Eigen::Index>(t) * d.x;
      frame = out.row(i).segment(at, d.x).transpose().cast<double>().array() * stdev + mean;
      features.row(i).segment(at, d.x) = frame.transpose();
    }
  return features;
}

void smooth_features(double* rows, int frames, int dims, double cutoff_hz) {
  if (cutoff_hz <= 0 || frames < 2) return;
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> map(rows, frames, dims);
  Eigen::MatrixXd columns = map;
  filtfilt(butterworth_lowpass(2, cutoff_hz, feature_fps), columns, feature_fps, cutoff_hz);
  map = columns;
}

void smooth_positions(std::vector<Vec3>& positions, int frames, double cutoff_hz) {
  // Frame-major Vec3s are frames x 57 doubles, row-major.
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  smooth_features(positions.data()->data(), frames, 3 * rig_joints, cutoff_hz);
}

WorldPoses world_poses(const Clip& clip) {
  WorldPoses poses;
  poses.joints = clip.skeleton.size();
  const std::size_t frames = static_cast<std::size_t>(clip.motion.frame_count()), joints = static_cast<std::size_t>(poses.joints);
  poses.rotations.resize(frames * joints);
  poses.positions.resize(frames * joints);
  for (std::size_t f = 0; f < frames; ++f)
    world_pose(clip.skeleton, clip.motion, static_cast<int>(f), std::span<Quat>(poses.rotations.data() + f * joints, joints),
               std::span<Vec3>(poses.positions.data() + f * joints, joints));
  return poses;
}

void WorldPoses::raise(int frame, double dy) {
  for (int j = 0; j < joints; ++j) position(frame, j).y() += dy;
}

void ground_feet(Clip& clip, double floor) {
  WorldPoses poses = world_poses(clip);
  ground_feet(clip, floor, poses);
}

namespace {

// Never below the floor: where a foot would still go under it by need[f], the body is
// raised by a smooth envelope of what is missing, not frame by frame (that would hand the
// foot's own vertical jitter to the whole body). A running maximum over +-2k frames
// smoothed twice by a box of +-k stays at or above every frame's need (each box average
// only sees values that cover it) and bends over 4k frames (k = 2: a quarter second);
// at the clip's ends, where the boxes are cut, the need itself is the floor.
void raise_above_floor(Clip& clip, WorldPoses& poses, const std::vector<double>& need) {
  const int frames = static_cast<int>(need.size());
  constexpr int k = 2;
  std::vector<double> envelope(static_cast<std::size_t>(frames)), boxed(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    double m = 0;
    for (int g = std::max(0, f - 2 * k); g <= std::min(frames - 1, f + 2 * k); ++g) m = std::max(m, need[static_cast<std::size_t>(g)]);
    envelope[static_cast<std::size_t>(f)] = m;
  }
  for (int pass = 0; pass < 2; ++pass) {
    for (int f = 0; f < frames; ++f) {
      double sum = 0;
      int n = 0;
      for (int g = std::max(0, f - k); g <= std::min(frames - 1, f + k); ++g) sum += envelope[static_cast<std::size_t>(g)], ++n;
      boxed[static_cast<std::size_t>(f)] = sum / n;
    }
    std::swap(envelope, boxed);
  }
  for (int f = 0; f < frames; ++f) {
    const double up = std::max(envelope[static_cast<std::size_t>(f)], need[static_cast<std::size_t>(f)]);
    if (up <= 0) continue;
    clip.motion.translation(f, 0).y() += up;
    poses.raise(f, up);
  }
}

}  // namespace

PlantedFeet planted_feet(const double* rows, int frames, int stride, int first) {
  PlantedFeet out;
  for (int k = 0; k < 2; ++k) {
    std::vector<unsigned char>& planted = out[static_cast<std::size_t>(k)];
    planted.resize(static_cast<std::size_t>(frames));
    for (int f = 0; f < frames; ++f)
      planted[static_cast<std::size_t>(f)] =
          rows[static_cast<std::size_t>(f) * static_cast<std::size_t>(stride) + static_cast<std::size_t>(first + k)] > 0.5;
    remove_short_runs(planted, 0, 3);
    remove_short_runs(planted, 1, 2);
  }
  return out;
}

void ground_feet(Clip& clip, double floor, WorldPoses& poses, const PlantedFeet* planted) {
  const int frames = clip.motion.frame_count();
  if (frames == 0) return;
  constexpr double still = 0.45;  // m/s: a planted foot joint moves slower than this
  auto at = [&](int f, int j) -> const Vec3& { return poses.position(f, j); };
  std::vector<double> low(static_cast<std::size_t>(frames)), shift(static_cast<std::size_t>(frames), 0.0);
  std::vector<char> slow(static_cast<std::size_t>(frames), 0);
  std::vector<double> speed(static_cast<std::size_t>(frames), 0.0);
  std::vector<int> contacts;
  for (int f = 0; f < frames; ++f) {
    int lowest = foot_joints[0];
    for (int j : foot_joints)
      if (at(f, j).y() < at(f, lowest).y()) lowest = j;
    low[static_cast<std::size_t>(f)] = at(f, lowest).y() - floor;
    const int g = f > 0 ? f - 1 : std::min(1, frames - 1);
    speed[static_cast<std::size_t>(f)] = (at(f, lowest) - at(g, lowest)).norm() * feature_fps;
  }
  // Motion whose feet never stand still (generated feet may slide) is grounded at its
  // slowest third of frames.
  std::vector<double> sorted = speed;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(frames / 3), sorted.end());
  const double threshold = std::max(still, sorted[static_cast<std::size_t>(frames / 3)]);
  for (int f = 0; f < frames; ++f) slow[static_cast<std::size_t>(f)] = speed[static_cast<std::size_t>(f)] <= threshold;
  // A contact is also near the lowest the feet get within half a second: the slow apex of
  // a jump is no contact.
  constexpr int reach = 15;
  constexpr double band = 0.05;
  std::vector<double> contact_low;  // the floor clearance each contact takes away
  for (int f = 0; f < frames; ++f) {
    if (planted) {
      // The lowest joint of the feet the model plants goes on the floor.
      double lowest = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 2; ++k)
        if ((*planted)[static_cast<std::size_t>(k)][static_cast<std::size_t>(f)])
          for (int j : {foot_joints[static_cast<std::size_t>(2 * k)], foot_joints[static_cast<std::size_t>(2 * k + 1)]})
            lowest = std::min(lowest, at(f, j).y() - floor);
      if (std::isfinite(lowest)) contacts.push_back(f), contact_low.push_back(lowest);
      continue;
    }
    double local = low[static_cast<std::size_t>(f)];
    for (int g = std::max(0, f - reach); g < std::min(frames, f + reach + 1); ++g)
      local = std::min(local, low[static_cast<std::size_t>(g)]);
    if (slow[static_cast<std::size_t>(f)] && low[static_cast<std::size_t>(f)] <= local + band)
      contacts.push_back(f), contact_low.push_back(low[static_cast<std::size_t>(f)]);
  }
  // The vertical shift: each contact's puts its foot on the floor, linear in between,
  // held before the first and after the last.
  auto interpolate = [&](const std::vector<int>& frames_at, const std::vector<double>& shifts) {
    for (std::size_t k = 0; k < frames_at.size(); ++k) {
      const int a = frames_at[k], b = k + 1 < frames_at.size() ? frames_at[k + 1] : frames;
      const double to = b < frames ? shifts[k + 1] : shifts[k];
      for (int f = a; f < b; ++f) shift[static_cast<std::size_t>(f)] = shifts[k] + (to - shifts[k]) * (f - a) / (b - a);
    }
    for (int f = 0; f < frames_at.front(); ++f) shift[static_cast<std::size_t>(f)] = shifts.front();
  };
  std::vector<double> contact_shift;
  for (double l : contact_low) contact_shift.push_back(-l);
  if (contacts.empty()) {
    const double lowest = *std::min_element(low.begin(), low.end());
    std::fill(shift.begin(), shift.end(), -lowest);
  } else {
    interpolate(contacts, contact_shift);
  }
  // Nobody stays airborne for a second (a high jump's flight is under 0.9 s). A longer
  // stretch without contact whose lowest foot joint rises above toe-standing height is a
  // generated body hovering with its feet never still: it is taken to touch the floor
  // wherever that joint is slowest within a quarter second either side and slow enough for
  // the foot locks below to hold it, so it comes down. These supports only ever lower the
  // body: a stretch that sinks is left to the floor clamp below.
  constexpr int longest_flight = 30, support_reach = 7;
  constexpr double hovering = 0.15;  // m: lower than this, a stretch may be toe-standing
  std::vector<int> anchors;          // the contacts and the supports, in frame order
  std::vector<double> anchor_shifts;
  for (std::size_t k = 0; k <= contacts.size(); ++k) {
    const int from = k == 0 ? 0 : contacts[k - 1] + 1, to = k < contacts.size() ? contacts[k] : frames;
    double highest = 0;  // of the lowest foot joint over the stretch, grounded by the contacts
    if (to - from > longest_flight)
      for (int f = from; f < to; ++f) highest = std::max(highest, low[static_cast<std::size_t>(f)] + shift[static_cast<std::size_t>(f)]);
    if (highest > hovering)
      for (int f = from; f < to; ++f) {
        double slowest = speed[static_cast<std::size_t>(f)];
        for (int g = std::max(from, f - support_reach); g < std::min(to, f + support_reach + 1); ++g)
          slowest = std::min(slowest, speed[static_cast<std::size_t>(g)]);
        const double down = -low[static_cast<std::size_t>(f)];
        if (speed[static_cast<std::size_t>(f)] <= slowest && speed[static_cast<std::size_t>(f)] < lockable_speed &&
            down < shift[static_cast<std::size_t>(f)]) {
          anchors.push_back(f), anchor_shifts.push_back(down);
        }
      }
    if (k < contacts.size()) anchors.push_back(contacts[k]), anchor_shifts.push_back(contact_shift[k]);
  }
  if (anchors.size() > contacts.size()) interpolate(anchors, anchor_shifts);  // some supports
  if (frames >= 8) {
    Eigen::MatrixXd column = Eigen::Map<Eigen::VectorXd>(shift.data(), frames);
    filtfilt(butterworth_lowpass(2, 3.0, feature_fps), column, feature_fps, 3.0);
    Eigen::Map<Eigen::VectorXd>(shift.data(), frames) = column;
  }
  std::vector<double> need(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    const double s = shift[static_cast<std::size_t>(f)];
    clip.motion.translation(f, 0).y() += s;
    poses.raise(f, s);
    need[static_cast<std::size_t>(f)] = -(low[static_cast<std::size_t>(f)] + s);
  }
  raise_above_floor(clip, poses, need);
}

namespace {

// The joints of one leg.
struct Leg {
  int hip, knee, ankle, toe;
};

// Rotates the chain hip-knee-ankle so the ankle reaches `target` (as near as the bone
// lengths allow), the knee bending in the plane it bends in now: hip_world and knee_world
// (the world rotations of the hip and knee joints) are updated.
void two_bone_ik(const Vec3& hip, const Vec3& knee, const Vec3& ankle, const Vec3& target, Quat& hip_world, Quat& knee_world) {
  const double a = (knee - hip).norm(), b = (ankle - knee).norm();
  if (a < 1e-9 || b < 1e-9) return;
  const double reach = std::clamp((target - hip).norm(), std::abs(a - b) + 1e-6, a + b - 1e-6);
  // The knee angle the reach needs, against the current one (law of cosines).
  auto interior = [&](double c) { return std::acos(std::clamp((a * a + b * b - c * c) / (2 * a * b), -1.0, 1.0)); };
  const double now = interior((ankle - hip).norm()), wanted = interior(reach);
  Vec3 axis = (knee - hip).cross(ankle - knee);
  // A straight leg bends as a knee does: about the thigh's lateral axis, the shin backwards
  // (the rig's rest pose faces +Z with X to the side).
  if (axis.norm() < 1e-9) axis = hip_world * Vec3::UnitX();
  axis.normalize();
  // Opening the interior angle by (wanted - now) turns the shin about the axis the other way.
  const Quat bend(Eigen::AngleAxisd(now - wanted, axis));
  knee_world = (bend * knee_world).normalized();
  const Vec3 new_ankle = knee + bend * (ankle - knee);
  const Quat swing = Quat::FromTwoVectors(new_ankle - hip, target - hip);
  hip_world = (swing * hip_world).normalized();
  knee_world = (swing * knee_world).normalized();
}

}  // namespace

void lock_feet(Clip& clip, double floor) {
  WorldPoses poses = world_poses(clip);
  lock_feet(clip, floor, poses, nullptr);
}

namespace {

constexpr Leg legs[2] = {{left_up_leg, left_leg, left_foot, left_toe}, {right_up_leg, right_leg, right_foot, right_toe}};

// Frames where the leg's foot is planted: toe within 5 cm of the floor (or ankle within
// 10 cm), the toe moving slower than `lockable_speed`. A break of at most two frames
// between two contacts is closed: no step lifts and re-plants a foot within 1/15 s, and
// each break would ease the lock out and back in while the foot is on the floor, sliding it.
std::vector<unsigned char> foot_contacts(const WorldPoses& poses, const Leg& leg, int frames, double floor) {
  std::vector<unsigned char> contact(static_cast<std::size_t>(frames), 0);
  for (int f = 0; f < frames; ++f) {
    const int g = f > 0 ? f - 1 : std::min(1, frames - 1);
    const Vec3 d = poses.position(f, leg.toe) - poses.position(g, leg.toe);
    const double speed = std::hypot(d.x(), d.z()) * feature_fps;
    contact[static_cast<std::size_t>(f)] =
        (poses.position(f, leg.toe).y() - floor < 0.05 || poses.position(f, leg.ankle).y() - floor < 0.10) && speed < lockable_speed;
  }
  constexpr int longest_break = 2;
  remove_short_runs(contact, 0, longest_break + 1);
  return contact;
}

}  // namespace

// The model's contacts of leg k when it has them, else those the feet's heights and speeds show.
std::vector<unsigned char> leg_contacts(const WorldPoses& poses, int k, int frames, double floor, const PlantedFeet* planted) {
  return planted ? (*planted)[static_cast<std::size_t>(k)] : foot_contacts(poses, legs[k], frames, floor);
}

// What lock_feet holds: with the model's contacts, also the frames where a foot it did not
// plant still stands near the floor, slowly (a missed contact slides there: skating 0.075
// of the frames with the model's contacts alone, 0.056 with both, against 0.062 in the
// training clips).
std::vector<unsigned char> lock_contacts(const WorldPoses& poses, int k, int frames, double floor, const PlantedFeet* planted) {
  std::vector<unsigned char> contact = foot_contacts(poses, legs[k], frames, floor);
  if (planted)
    for (std::size_t f = 0; f < contact.size(); ++f) contact[f] = contact[f] || (*planted)[static_cast<std::size_t>(k)][f];
  return contact;
}

void anchor_root(Clip& clip, double floor) {
  WorldPoses poses = world_poses(clip);
  anchor_root(clip, floor, poses, nullptr);
}

void anchor_root(Clip& clip, double floor, WorldPoses& poses, const PlantedFeet* planted) {
  const int frames = clip.motion.frame_count();
  if (frames < 2) return;
  const std::vector<unsigned char> contacts[2] = {leg_contacts(poses, 0, frames, floor, planted),
                                                  leg_contacts(poses, 1, frames, floor, planted)};
  // The body moves against the slide of its planted feet (their mean, ankle and toe), so a
  // foot that slid stays nearer where it was put down.
  auto foot = [&](int f, const Leg& leg) { return Vec3(0.5 * (poses.position(f, leg.ankle) + poses.position(f, leg.toe))); };
  std::vector<Vec3> offset(static_cast<std::size_t>(frames), Vec3::Zero());
  for (int f = 1; f < frames; ++f) {
    Vec3 slide = Vec3::Zero();
    int standing = 0;  // feet planted on this frame and the one before
    for (int k = 0; k < 2; ++k) {
      const std::vector<unsigned char>& c = contacts[k];
      if (!c[static_cast<std::size_t>(f)] || !c[static_cast<std::size_t>(f - 1)]) continue;
      slide += foot(f, legs[k]) - foot(f - 1, legs[k]);
      ++standing;
    }
    offset[static_cast<std::size_t>(f)] = offset[static_cast<std::size_t>(f - 1)];
    if (standing) offset[static_cast<std::size_t>(f)] -= Vec3(slide.x(), 0, slide.z()) / standing;
  }
  // Low-passed as the vertical shift is: the body's speed changes smoothly where a
  // contact begins or ends (unfiltered, the jerk ratio rose from 1.1 to 1.6).
  constexpr double hz = 3.0;
  if (frames >= 8) {
    Eigen::MatrixXd columns(frames, 2);
    for (int f = 0; f < frames; ++f)
      columns(f, 0) = offset[static_cast<std::size_t>(f)].x(), columns(f, 1) = offset[static_cast<std::size_t>(f)].z();
    filtfilt(butterworth_lowpass(2, hz, feature_fps), columns, feature_fps, hz);
    for (int f = 0; f < frames; ++f) offset[static_cast<std::size_t>(f)] = Vec3(columns(f, 0), 0, columns(f, 1));
  }
  for (int f = 0; f < frames; ++f) {
    const Vec3& o = offset[static_cast<std::size_t>(f)];
    clip.motion.translation(f, 0) += o;
    for (Vec3& p : poses.frame_positions(f)) p += o;
  }
}

void lock_feet(Clip& clip, double floor, WorldPoses& poses, const PlantedFeet* planted) {
  const int frames = clip.motion.frame_count();
  if (frames < 3) return;
  const Skeleton& skeleton = clip.skeleton;
  // Contacts and targets come from the poses as they were before any lock.
  const std::vector<Vec3> p = poses.positions;
  const int joints = poses.joints;
  auto at = [&](int f, int j) -> const Vec3& {
    return p[static_cast<std::size_t>(f) * static_cast<std::size_t>(joints) + static_cast<std::size_t>(j)];
  };
  // Frames of ramp before and after a lock. Where the feet's heights and speeds find the
  // contacts, 5 (3 put knee jerk at 1.4x real). Where the model predicts them, 4: the legs'
  // jerk is 0.81x that of the training clips (5 took it to 0.68-0.73x), and with 3 (0.90x)
  // the correction stepped a foot at 6.2 m/s, faster than real feet move (5.3).
  const int blend = planted ? 4 : 5;
  for (int k = 0; k < 2; ++k) {
    const Leg& leg = legs[k];
    const std::vector<unsigned char> contact = lock_contacts(poses, k, frames, floor, planted);
    // Each contact interval: the ankle and toe at their mean place over it.
    std::vector<double> weight(static_cast<std::size_t>(frames), 0.0);
    std::vector<Vec3> ankle_target(static_cast<std::size_t>(frames), Vec3::Zero()),
        toe_target(static_cast<std::size_t>(frames), Vec3::Zero());
    std::vector<double> share(static_cast<std::size_t>(frames), 0.0);
    for (int f = 0; f < frames;) {
      if (!contact[static_cast<std::size_t>(f)]) {
        ++f;
        continue;
      }
      // The lock ends where the contact does, or where the leg could no longer reach the
      // planted ankle without straightening fully (the foot then lifts and re-plants).
      const double leg_length = (at(f, leg.knee) - at(f, leg.hip)).norm() + (at(f, leg.ankle) - at(f, leg.knee)).norm();
      int end = f;
      while (end < frames && contact[static_cast<std::size_t>(end)] && (at(end, leg.hip) - at(f, leg.ankle)).norm() < 0.995 * leg_length)
        ++end;
      if (end == f) {
        ++f;
        continue;
      }
      // Held at the contact's mean place: half the slide is taken back at each end, not
      // all of it at one.
      Vec3 ankle_mean = Vec3::Zero(), toe_mean = Vec3::Zero();
      for (int g = f; g < end; ++g) ankle_mean += at(g, leg.ankle) / (end - f), toe_mean += at(g, leg.toe) / (end - f);
      // Held fully through the contact; the lock eases in and out over `blend` frames
      // outside it (smoothstep), while the foot is still or again in the air: ramps inside
      // slid the planted foot. Where two locks' ramps overlap, their places are blended by
      // weight, so the foot never jumps from one to the other.
      auto smoothstep = [](double u) { return u * u * (3 - 2 * u); };
      for (int g = std::max(0, f - blend); g < std::min(frames, end + blend); ++g) {
        const double w = g < f      ? smoothstep(1.0 - static_cast<double>(f - g) / (blend + 1))
                         : g >= end ? smoothstep(1.0 - static_cast<double>(g - end + 1) / (blend + 1))
                                    : 1.0;
        weight[static_cast<std::size_t>(g)] = std::max(weight[static_cast<std::size_t>(g)], w);
        share[static_cast<std::size_t>(g)] += w;
        ankle_target[static_cast<std::size_t>(g)] += w * ankle_mean;
        toe_target[static_cast<std::size_t>(g)] += w * toe_mean;
      }
      f = end;
    }
    for (int f = 0; f < frames; ++f)
      if (share[static_cast<std::size_t>(f)] > 0) {
        ankle_target[static_cast<std::size_t>(f)] /= share[static_cast<std::size_t>(f)];
        toe_target[static_cast<std::size_t>(f)] /= share[static_cast<std::size_t>(f)];
      }
    for (int f = 0; f < frames; ++f) {
      const double w = weight[static_cast<std::size_t>(f)];
      if (w <= 0) continue;
      // The other leg's lock does not move this leg's joints or their parents.
      const std::span<Quat> rotations = poses.frame_rotations(f);
      const std::span<Vec3> positions = poses.frame_positions(f);
      const Vec3& hip = positions[static_cast<std::size_t>(leg.hip)];
      const Vec3& knee = positions[static_cast<std::size_t>(leg.knee)];
      const Vec3& ankle = positions[static_cast<std::size_t>(leg.ankle)];
      const Vec3& toe = positions[static_cast<std::size_t>(leg.toe)];
      const Vec3 target = ankle + w * (ankle_target[static_cast<std::size_t>(f)] - ankle);
      const Vec3 toe_goal = toe + w * (toe_target[static_cast<std::size_t>(f)] - toe);
      Quat hip_world = rotations[static_cast<std::size_t>(leg.hip)], knee_world = rotations[static_cast<std::size_t>(leg.knee)];
      const Quat ankle_world = rotations[static_cast<std::size_t>(leg.ankle)];
      two_bone_ik(hip, knee, ankle, target, hip_world, knee_world);
      // The foot points at its toe goal from where the ankle now is.
      const Quat hip_turn = hip_world * rotations[static_cast<std::size_t>(leg.hip)].conjugate();  // how the thigh turned
      const Vec3 new_knee = hip + hip_turn * (knee - hip);
      const Vec3 new_ankle = new_knee + knee_world * local_translation(skeleton, clip.motion, f, leg.ankle);
      const Vec3 foot_now = ankle_world * local_translation(skeleton, clip.motion, f, leg.toe);
      const Quat foot_world = (Quat::FromTwoVectors(foot_now, toe_goal - new_ankle) * ankle_world).normalized();
      const int parent = skeleton[leg.hip].parent;
      const Quat parent_world = parent < 0 ? Quat::Identity() : rotations[static_cast<std::size_t>(parent)];
      clip.motion.rotation(f, leg.hip) = (parent_world.conjugate() * hip_world).normalized();
      clip.motion.rotation(f, leg.knee) = (hip_world.conjugate() * knee_world).normalized();
      clip.motion.rotation(f, leg.ankle) = (knee_world.conjugate() * foot_world).normalized();
      // The leg's world pose as FK of the new local rotations gives it (the toe is a leaf).
      rotations[static_cast<std::size_t>(leg.hip)] = parent_world * clip.motion.rotation(f, leg.hip);
      rotations[static_cast<std::size_t>(leg.knee)] = rotations[static_cast<std::size_t>(leg.hip)] * clip.motion.rotation(f, leg.knee);
      rotations[static_cast<std::size_t>(leg.ankle)] = rotations[static_cast<std::size_t>(leg.knee)] * clip.motion.rotation(f, leg.ankle);
      rotations[static_cast<std::size_t>(leg.toe)] = rotations[static_cast<std::size_t>(leg.ankle)] * clip.motion.rotation(f, leg.toe);
      for (int j : {leg.knee, leg.ankle, leg.toe}) {
        const int up = skeleton[j].parent;
        positions[static_cast<std::size_t>(j)] = positions[static_cast<std::size_t>(up)] +
                                                 rotations[static_cast<std::size_t>(up)] * local_translation(skeleton, clip.motion, f, j);
      }
    }
  }
  // A leg that could not reach its planted foot may have pointed the toe below the floor.
  std::vector<double> need(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    double low = std::numeric_limits<double>::infinity();
    for (int j : foot_joints) low = std::min(low, poses.position(f, j).y() - floor);
    need[static_cast<std::size_t>(f)] = -low;
  }
  raise_above_floor(clip, poses, need);
}

std::pair<double, double> bone_length_error(const RestOffsets& rest, const std::vector<Vec3>& positions) {
  const std::size_t frames = positions.size() / rig_joints;
  double sum = 0, worst = 0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < frames; ++f)
    for (int j = 1; j < rig_joints; ++j) {
      const double rest_length = rest[static_cast<std::size_t>(j)].norm();
      if (rest_length < 1e-6) continue;
      const Vec3& a = positions[f * rig_joints + static_cast<std::size_t>(j)];
      const Vec3& b = positions[f * rig_joints + static_cast<std::size_t>(rig_parents[static_cast<std::size_t>(j)])];
      const double e = std::abs((a - b).norm() - rest_length) / rest_length;
      sum += e, worst = std::max(worst, e), ++n;
    }
  return {n ? sum / static_cast<double>(n) : 0.0, worst};
}

Decoded decode_features(const Model& model, const double* rows, int frames, const BodyFrame& first, const DecodeOptions& options) {
  Decoded out;
  const int dims = model.config.dims.x;
  if (model.kind == FeatureKind::rotations) {
    std::vector<double> smoothed(rows, rows + static_cast<std::size_t>(frames) * static_cast<std::size_t>(dims));
    if (options.trunk_smooth_hz > 0 && options.trunk_smooth_hz != options.smooth_hz && frames >= 2) {
      // The trunk (hips, spine, chest, neck) carries the head and arms on its lever: its
      // rotation noise moves them most, where real trunks turn slowly.
      std::vector<bool> trunk(static_cast<std::size_t>(dims), false);
      for (int k = 0; k < static_cast<int>(posed_joints.size()); ++k) {
        const int j = posed_joints[static_cast<std::size_t>(k)];
        if (j == hips || j == spine || j == spine1 || j == neck1)
          for (int c = 0; c < 6; ++c) trunk[static_cast<std::size_t>(4 + 6 * k + c)] = true;
      }
      std::vector<double> low = smoothed;
      smooth_features(low.data(), frames, dims, options.trunk_smooth_hz);
      smooth_features(smoothed.data(), frames, dims, options.smooth_hz);
      for (int f = 0; f < frames; ++f)
        for (int c = 0; c < dims; ++c)
          if (trunk[static_cast<std::size_t>(c)])
            smoothed[static_cast<std::size_t>(f) * static_cast<std::size_t>(dims) + static_cast<std::size_t>(c)] =
                low[static_cast<std::size_t>(f) * static_cast<std::size_t>(dims) + static_cast<std::size_t>(c)];
    } else {
      smooth_features(smoothed.data(), frames, dims, options.smooth_hz);
    }
    out.clip = clip_from_rotation_features(smoothed.data(), frames, model.rest_offsets, first, dims);
    if (model.contacts) out.planted = planted_feet(smoothed.data(), frames, dims, rotation_dims);
  } else {
    out.raw_positions = positions_from_features(rows, frames, first);
    std::vector<Vec3> positions = out.raw_positions;
    smooth_positions(positions, frames, options.smooth_hz);
    PoseFit fit = fit_pose(model.rest_offsets, positions, frames);
    out.fit_mean = fit.mean_error, out.fit_max = fit.max_error;
    out.clip = std::move(fit.clip);
  }
  WorldPoses poses = world_poses(out.clip);
  if (model.kind == FeatureKind::rotations) out.raw_positions = poses.positions;
  std::tie(out.bone_mean, out.bone_max) = bone_length_error(model.rest_offsets, out.raw_positions);
  if (options.ground) {
    const PlantedFeet* planted = model.contacts && options.use_contacts ? &out.planted : nullptr;
    ground_feet(out.clip, first.origin.y(), poses, planted);
    anchor_root(out.clip, first.origin.y(), poses, planted);
    lock_feet(out.clip, first.origin.y(), poses, planted);
  }
  return out;
}

std::vector<Decoded> decode_sequences(const Model& model, const Eigen::MatrixXd& features, int frames, const BodyFrame& first,
                                      const DecodeOptions& options, int threads, const std::vector<double>& before) {
  const int count = static_cast<int>(features.rows()), dims = model.config.dims.x;
  std::vector<Decoded> out(static_cast<std::size_t>(count));
  const int parts = std::clamp(threads, 1, std::max(1, count));
  run_parts(static_cast<std::size_t>(parts), [&](std::size_t part) {
    for (int i = static_cast<int>(part); i < count; i += parts) {
      std::vector<double> rows(before);
      const Eigen::RowVectorXd row = features.row(i);
      rows.insert(rows.end(), row.data(), row.data() + static_cast<std::ptrdiff_t>(frames) * dims);
      out[static_cast<std::size_t>(i)] =
          decode_features(model, rows.data(), static_cast<int>(rows.size() / static_cast<std::size_t>(dims)), first, options);
    }
  });
  return out;
}

}  // namespace mtk::vrnn
