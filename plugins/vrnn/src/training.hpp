#pragma once
// Training the VRNN on a dataset: Adam over shuffled mini-batches, validation every epoch,
// the best-on-validation parameters kept, checkpoints with the optimizer state, a CSV log.

#include "dataset.hpp"
#include "model_file.hpp"

#include <filesystem>
#include <iosfwd>
#include <optional>

namespace mtk::vrnn {

struct TrainingOptions {
  Dims dims;
  bool standard_first_prior = true;
  int epochs = 2000;
  int batch = 1600;
  double learning_rate = 1e-3;
  double kl_weight = 1.0;
  int kl_warmup = 0;  // epochs over which the KL weight ramps from 0 to kl_weight
  std::uint64_t seed = 1;
  int threads = 1;
  int tile = 16;                 // sequences per tile of work (small tiles stay in cache)
  int checkpoint_every = 50;     // epochs
  std::filesystem::path output;  // the model (best on validation)
  std::filesystem::path checkpoint, log;
  std::optional<std::filesystem::path> resume;
  std::string command;  // recorded in the model
};

// Standardized windows as rows (count x window*58), float.
Matrix<float> window_matrix(const Dataset& data, const std::vector<Dataset::Window>& windows, const Model& model);

// Mean and deviation of every feature over the training windows; rest offsets of the rig.
void fit_standardization(const Dataset& data, Model& model);

struct LossSummary {
  double loss = 0, reconstruction = 0, kl = 0;  // per sequence (sums over its frames), as trained
};
// Loss over a set of windows with fixed noise (the validation/test estimate).
LossSummary evaluate_loss(const Model& model, const Matrix<float>& windows, int window, int threads);

Model train(const Dataset& data, const TrainingOptions& options, std::ostream& progress, bool interactive);

}  // namespace mtk::vrnn
