#pragma once
// Generation: sample the learned prior, decode, feed back; then a clip on the rig skeleton
// (forward kinematics of generated rotations, or a pose fit to generated positions), an
// optional zero-phase low-pass (the jitter remedy) and feet put on the floor.

#include "model_file.hpp"

#include <mtk/clip.hpp>

#include <array>
#include <functional>
#include <span>
#include <vector>

namespace mtk::vrnn {

// De-standardized features of `count` sequences of `frames`: count x (frames*x). With
// `prime` (prime_frames de-standardized rows) every sequence continues it; else, when the
// model has starts, sequence i continues the start its own random stream picks.
// `temperature` scales the latent noise (1: the learned prior as it is; below 1 samples
// nearer its mean: steadier motion, less variety).
// The sequences are cut by their count alone into blocks of equal size (to one) that run on up to
// `threads` threads, so the output does not depend on the thread count: up to 16 one
// block, more an even number of blocks of at most 24 (36: two of 18), which keeps two or
// four cores equally busy. For 36 sequences two blocks of 18 took 18.8 ms in the model on
// 2 threads and 35.5 on one, three of 12 25.1 and 37.2 (medians of 3 interleaved runs).
int generation_blocks(int count);
// `first`: the index of the first sequence made (sequences first..first+count-1 of `seed`,
// each with its own noise and start), so a long run can be made a part at a time.
// `latent_correlation` rho in [0, 1): the noise of each latent dimension follows an AR(1)
// process, e_t = rho e_(t-1) + sqrt(1 - rho^2) n_t, so each step's draw is still a standard
// normal (the prior's spread, so the variety, stays) but neighbouring frames draw alike:
// the decoded motion stops jumping from one pose to another from frame to frame. 0: the
// paper's independent draws.
// `feed(sequence, step, row)`, when given, may change each generated row (standardized, x
// floats; sequence counted from `first`) before the model reads it back: steering writes
// its control columns there. Sequences run in parallel, each on one thread.
// `start_pool`, when not empty, holds the starts sequences may begin from (an action's).
// `action_guidance` w > 0, for a model with actions (actions.hpp): classifier-free guidance
// (Ho and Salimans 2022, as MDM generates actions): each sequence runs twice on the same
// noise, reading its action and reading none, and each step's frame is the unasked one
// plus w times the difference, read back by both; 1 is the asked model alone, more follows
// the action more strongly (twice the work).
using FrameFeed = std::function<void(int sequence, int step, float* row)>;
Eigen::MatrixXd generate_features(const Model& model, int count, int frames, std::uint64_t seed, const std::vector<double>& prime = {},
                                  int prime_frames = 0, double temperature = 1.0, int threads = 1, int first = 0,
                                  double latent_correlation = 0.0, const FrameFeed& feed = {}, const std::vector<int>& start_pool = {},
                                  double action_guidance = 0.0);

// Which of the model's starts sequence i of `seed` continues (-1: the model has none);
// the first start_count() sequences of a seed start from different snippets. With a pool,
// one of its starts, the first pool-size sequences each from another.
int start_of(const Model& model, std::uint64_t seed, int sequence, const std::vector<int>& start_pool = {});

// Zero-phase Butterworth (order 2) on every coordinate of world positions (frames x 19),
// cutoff in Hz at 30 fps; 0 leaves them as they are.
void smooth_positions(std::vector<Vec3>& positions, int frames, double cutoff_hz);
// The same on every column of frames x dims feature rows.
void smooth_features(double* rows, int frames, int dims, double cutoff_hz);

inline Skeleton rig_skeleton(const Model& model) { return rig_skeleton(model.rest_offsets); }
inline PoseFit fit_pose(const Model& model, const std::vector<Vec3>& positions, int frames) {
  return fit_pose(model.rest_offsets, positions, frames);
}

// Feet on the floor (y = floor) without changing the pose: frames whose lowest foot joint
// (ankles, toes) stands still (or is among the slowest third of the clip's, when its feet
// never stand still), near the lowest the feet get within half a second, are
// contacts and get the vertical root shift that puts that joint on the floor; between
// contacts the shift is interpolated (a jump keeps its arc),
// low-passed at 3 Hz so it never pops, and raised wherever a foot would still go below
// the floor.
void ground_feet(Clip& clip, double floor = 0);

// Which feet are planted, frame by frame (left, right; 1: planted), as a model with contact
// columns predicts them. Given to the clean-up below, they decide where feet stand instead
// of the heights and speeds of the generated feet: a foot the model plants is held there
// even where it hovers or slides, and a foot it swings is never locked.
using PlantedFeet = std::array<std::vector<unsigned char>, 2>;
// The contact columns of `frames` rows of `stride` features (de-standardized, starting at
// column `first`): planted where above one half, a gap of up to two frames between two
// contacts closed and a contact of one frame dropped.
PlantedFeet planted_feet(const double* rows, int frames, int stride, int first);

// World rotations and positions of every joint of every frame, frame-major: one FK pass
// shared by decoding, grounding and foot locking, each keeping it true to the clip.
struct WorldPoses {
  int joints = 0;
  std::vector<Quat> rotations;
  std::vector<Vec3> positions;
  Vec3& position(int frame, int joint) { return positions[index(frame, joint)]; }
  const Vec3& position(int frame, int joint) const { return positions[index(frame, joint)]; }
  std::span<Quat> frame_rotations(int frame) { return {rotations.data() + index(frame, 0), static_cast<std::size_t>(joints)}; }
  std::span<Vec3> frame_positions(int frame) { return {positions.data() + index(frame, 0), static_cast<std::size_t>(joints)}; }
  void raise(int frame, double dy);  // every joint of the frame by dy (a root shift)

 private:
  std::size_t index(int frame, int joint) const {
    return static_cast<std::size_t>(frame) * static_cast<std::size_t>(joints) + static_cast<std::size_t>(joint);
  }
};
WorldPoses world_poses(const Clip& clip);
// The same with the clip's poses given; they are updated with it. With `planted`, the
// contacts are the frames where a foot is planted, and the lowest joint of the planted
// feet is put on the floor there.
void ground_feet(Clip& clip, double floor, WorldPoses& poses, const PlantedFeet* planted = nullptr);

// The body moves against the horizontal slide of its planted feet (contacts as lock_feet
// finds them; with both planted, their mean slide), the correction low-passed at 3 Hz: a
// generated body drifting over feet that should stand is brought back over them, so the
// lock that follows has little left to hold. Only the root translation changes.
void anchor_root(Clip& clip, double floor = 0);
void anchor_root(Clip& clip, double floor, WorldPoses& poses, const PlantedFeet* planted = nullptr);

// Planted feet that slide are held still: a foot whose toe is within 5 cm of the floor
// (or ankle within 10 cm) and moves slower than 2 m/s is in contact (a break of one or two
// frames between two contacts closed); through each contact
// its ankle and toe keep their mean place over it, reached by a two-bone IK of hip and
// knee (the knee bends in its own plane) and a foot rotation pointing at the toe, eased in
// and out over 3 frames before and after it (places blended where two locks' ramps meet).
// A lock ends early where the leg could not reach the planted ankle without straightening
// fully; a frame left with a foot below the floor is raised. Bone lengths stay the rig's.
// With `planted`, a foot is held where it is planted, and also where the rule above finds it
// standing though the model did not plant it.
void lock_feet(Clip& clip, double floor = 0);
void lock_feet(Clip& clip, double floor, WorldPoses& poses, const PlantedFeet* planted = nullptr);

// Built with designated initializers: a member added between two others must not shift them.
struct DecodeOptions {
  double smooth_hz = 0;
  bool ground = true;          // ground_feet, anchor_root, then lock_feet
  double trunk_smooth_hz = 0;  // rotation models: the trunk's own cutoff (0: smooth_hz)
  bool use_contacts = true;    // a model with contact columns: plant the feet where it says
};
struct Decoded {
  Clip clip;
  std::vector<Vec3> raw_positions;     // what the model gave, before any fit (frames x 19)
  double fit_mean = 0, fit_max = 0;    // pose fit error, metres (0 for rotation models)
  double bone_mean = 0, bone_max = 0;  // relative bone-length deviation of raw_positions from the rig
  PlantedFeet planted;                 // a model with contact columns: its predicted contacts
};
// Feature rows of one sequence as a clip; the first frame placed at `first`.
Decoded decode_features(const Model& model, const double* rows, int frames, const BodyFrame& first, const DecodeOptions& options);

// decode_features of every row of `features` (count x frames*x, de-standardized), each
// after the rows `before` (decoded too: a primed clip's frames), on up to `threads` threads.
std::vector<Decoded> decode_sequences(const Model& model, const Eigen::MatrixXd& features, int frames, const BodyFrame& first,
                                      const DecodeOptions& options, int threads = 1, const std::vector<double>& before = {});

// Mean and max relative deviation of bone lengths in `positions` from the rest offsets.
std::pair<double, double> bone_length_error(const RestOffsets& rest, const std::vector<Vec3>& positions);

}  // namespace mtk::vrnn
