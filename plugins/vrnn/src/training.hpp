#pragma once
// Training the VRNN on a dataset: Adam over shuffled mini-batches, validation every epoch,
// the best-on-validation parameters kept, checkpoints with the optimizer state, a CSV log.

#include "dataset.hpp"
#include "model_file.hpp"

#include <mtk/plugin/synthesizer.hpp>

#include <filesystem>
#include <iosfwd>
#include <optional>

namespace mtk::vrnn {

struct TrainingOptions {
  FeatureKind kind = FeatureKind::positions;
  bool controls = false;  // learn steering (controls.hpp)
  // Learn these actions (actions.hpp; the data's clips labelled by label_clips).
  std::vector<std::string> actions;
  Dims dims;  // dims.x follows from kind
  bool standard_first_prior = true;
  int epochs = 2000;
  int batch = 1600;
  double learning_rate = 1e-3;
  double kl_weight = 1.0;
  int kl_warmup = 0;  // epochs over which the KL weight ramps from 0 to kl_weight
  // Scheduled sampling: the share of steps whose recurrence reads the model's own
  // prediction rises from 0 at epoch sampling_start to `sampling` over sampling_ramp epochs.
  double sampling = 0;
  int sampling_start = 0, sampling_ramp = 1;
  // Keep the parameters of the best epoch on validation (teacher-forced loss), or of the
  // last: with scheduled sampling the teacher-forced loss rises as the model learns to
  // run on its own, so the best of it is an early model.
  bool keep_last = false;
  // Stochastic weight averaging: from this epoch (1-based) on, the parameters at the end of
  // every epoch are averaged, and the average is what the model keeps (0: off).
  int average_from = 0;
  std::uint64_t seed = 1;
  int threads = 1;
  int tile = 16;                 // sequences per tile of work (small tiles stay in cache)
  int checkpoint_every = 50;     // epochs
  std::filesystem::path output;  // the model (best on validation)
  std::filesystem::path checkpoint, log;
  std::optional<std::filesystem::path> resume;
  std::string command;               // recorded in the model
  TaskObserver* observer = nullptr;  // told every epoch, when given
};

// Standardized windows as rows (count x window*x), float. A model with controls gets each
// window's drawn from (control_seed, epoch, the window): epoch 0 for fixed sets
// (validation, test), the training epoch plus one in training, so a window is asked for
// other tasks in other epochs.
Matrix<float> window_matrix(const Dataset& data, const std::vector<Dataset::Window>& windows, const Model& model,
                            std::uint64_t control_seed = 1, std::uint64_t epoch = 0);

// The rig's rest pose from the data: the mean bone length of each limb along a fixed
// direction (legs down, arms out to the side, feet forward), and the mean body-frame
// offset of the rigid torso pieces, in world axes facing +Z.
RestOffsets rig_rest_offsets(const Dataset& data);

// The rest offsets of the rig, then the mean and deviation of every feature over the
// training windows (the data must hold the model's kind of features).
void fit_standardization(const Dataset& data, Model& model);

// `count` snippets of `frames` standardized training frames, drawn with `seed`, as the
// model's starts. A model with actions draws them action by action in turn (each start
// reading its action), so every action has starts of its own.
void pick_starts(const Dataset& data, Model& model, int count, int frames, std::uint64_t seed);

struct LossSummary {
  double loss = 0, reconstruction = 0, kl = 0;  // per sequence (sums over its frames), as trained
};
// Loss over a set of windows with fixed noise (the validation/test estimate).
LossSummary evaluate_loss(const Model& model, const Matrix<float>& windows, int window, int threads);

Model train(const Dataset& data, const TrainingOptions& options, std::ostream& progress, bool interactive);

}  // namespace mtk::vrnn
