#pragma once
// One training step over a batch: the batch is cut into fixed-size tiles of sequences
// that run on the available threads, each into its own gradient buffer, summed in tile
// order afterwards. The noise of sequence k comes from (seed, step, k) alone. So a seed
// gives bit-identical training whatever the thread count.

#include "adam.hpp"
#include "vrnn.hpp"

#include <memory>
#include <numbers>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace mtk::vrnn {

template <class S>
class BatchTrainer {
 public:
  BatchTrainer(const Layout& layout, int steps, int tile_size, int threads)
      : layout_(layout), steps_(steps), tile_(tile_size), threads_(std::max(1, threads)) {}

  // `windows` [count x steps*x], one standardized window per row; `first`..`first+count`
  // are their indices in the epoch's order (for the noise). Fills `grads` with the
  // gradient of the batch loss (mean over sequences) and returns the loss terms.
  // `sampling`: the probability that the LSTM reads the model's own one-step prediction
  // instead of the real frame, per step and sequence (scheduled sampling; 0: never).
  TileLoss gradient(const Buffer<S>& params, Buffer<S>& grads, const Matrix<S>& windows, std::uint64_t seed, std::uint64_t step,
                    S kl_weight, bool standard_first_prior, double sampling = 0) {
    return run(params, &grads, windows, seed, stream_training_noise, step, kl_weight, standard_first_prior, sampling);
  }
  // The loss terms alone (mean over the windows), with noise from `stream`.
  TileLoss loss(const Buffer<S>& params, const Matrix<S>& windows, std::uint64_t seed, std::uint64_t stream, std::uint64_t step,
                S kl_weight, bool standard_first_prior) {
    return run(params, nullptr, windows, seed, stream, step, kl_weight, standard_first_prior);
  }

  int threads() const { return threads_; }

 private:
  TileLoss run(const Buffer<S>& params, Buffer<S>* grads, const Matrix<S>& windows, std::uint64_t seed, std::uint64_t stream,
               std::uint64_t step, S kl_weight, bool standard_first_prior, double sampling = 0) {
    const Dims& d = layout_.dims();
    const int count = static_cast<int>(windows.rows());
    const int tiles = (count + tile_ - 1) / tile_;
    tile_grads_.resize(static_cast<std::size_t>(tiles));
    tile_loss_.assign(static_cast<std::size_t>(tiles), TileLoss{});
    const S scale = S(1) / S(count);
    if (workers_.size() != static_cast<std::size_t>(threads_)) {
      workers_.clear();
      workers_.resize(static_cast<std::size_t>(threads_));
    }
#pragma omp parallel for schedule(static, 1) num_threads(threads_)
    for (int k = 0; k < tiles; ++k) {
#if defined(_OPENMP)
      Worker& w = workers_[static_cast<std::size_t>(omp_get_thread_num())];
#else
      Worker& w = workers_[0];
#endif
      const int first = k * tile_, b = std::min(tile_, count - first);
      if (!w.trainer || w.trainer->batch() != b) w.trainer = std::make_unique<TileTrainer<S>>(layout_, b, steps_);
      w.x.resize(static_cast<Eigen::Index>(b) * steps_, d.x);
      w.eps.resize(static_cast<Eigen::Index>(b) * steps_, d.z);
      w.noise.resize(steps_, d.z);
      for (int i = 0; i < b; ++i) {
        // Time-major tile; the sequence's own noise stream.
        for (int t = 0; t < steps_; ++t) w.x.row(t * b + i) = windows.row(first + i).segment(static_cast<Eigen::Index>(t) * d.x, d.x);
        Random rng(seed, stream, (step << 24) ^ static_cast<std::uint64_t>(first + i));
        fill_normal(w.noise, rng);
        for (int t = 0; t < steps_; ++t) w.eps.row(t * b + i) = w.noise.row(t);
      }
      auto& g = tile_grads_[static_cast<std::size_t>(k)];
      if (grads) g.assign(layout_.size(), S(0));
      const Matrix<S>* x_in = nullptr;
      if (sampling > 0) {
        // Pass 1, teacher-forced: what the model would generate at each step; then each
        // step of each sequence reads that instead of the real frame with probability
        // `sampling` (the sequence's own stream draws the prior noise and the choices).
        w.trainer->run(params.data(), nullptr, w.x, w.eps, scale, kl_weight, standard_first_prior, false);
        w.prior_eps.resize(w.eps.rows(), d.z);
        w.x_in = w.x;
        for (int i = 0; i < b; ++i) {
          Random rng(seed, stream_sampling, (step << 24) ^ static_cast<std::uint64_t>(first + i));
          fill_normal(w.noise, rng);
          for (int t = 0; t < steps_; ++t) w.prior_eps.row(t * b + i) = w.noise.row(t);
        }
        w.trainer->predict_from_prior(params.data(), w.prior_eps, w.predicted);
        for (int i = 0; i < b; ++i) {
          Random rng(seed, stream_sampling, ((step << 24) ^ static_cast<std::uint64_t>(first + i)) + 0x9e3779b97f4a7c15ull);
          for (int t = 0; t < steps_; ++t)
            if (rng.uniform() < sampling) {
              w.x_in.row(t * b + i).head(d.x - d.inputs_only) = w.predicted.row(t * b + i).head(d.x - d.inputs_only);
            }
        }
        x_in = &w.x_in;
      }
      tile_loss_[static_cast<std::size_t>(k)] = w.trainer->run(params.data(), grads ? g.data() : nullptr, w.x, w.eps, scale, kl_weight,
                                                               standard_first_prior, grads != nullptr, x_in);
    }
    if (grads) grads->assign(layout_.size(), S(0));
    TileLoss total;
    for (int k = 0; k < tiles; ++k) {
      if (grads) {
        const auto& g = tile_grads_[static_cast<std::size_t>(k)];
        for (std::size_t i = 0; i < grads->size(); ++i) (*grads)[i] += g[i];
      }
      total.reconstruction += tile_loss_[static_cast<std::size_t>(k)].reconstruction;
      total.kl += tile_loss_[static_cast<std::size_t>(k)].kl;
    }
    return total;
  }

  struct Worker {
    std::unique_ptr<TileTrainer<S>> trainer;
    Matrix<S> x, eps, noise, x_in, prior_eps, predicted;
  };
  const Layout& layout_;
  int steps_, tile_, threads_;
  std::vector<Worker> workers_;
  std::vector<Buffer<S>> tile_grads_;
  std::vector<TileLoss> tile_loss_;
};

}  // namespace mtk::vrnn
