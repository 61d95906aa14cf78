#pragma once
// The VRNN's parameters live in one flat buffer; every tensor is a named view into it.
// The optimizer, checkpoints and gradient checks all see the same memory, and a gradient
// buffer has exactly the same layout.

#include <Eigen/Core>
#include <Eigen/StdVector>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace mtk::vrnn {

template <class S>
using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class S>
using MatrixMap = Eigen::Map<Matrix<S>>;
template <class S>
using ConstMatrixMap = Eigen::Map<const Matrix<S>>;
template <class S>
using RowVector = Eigen::Matrix<S, 1, Eigen::Dynamic>;
template <class S>
using RowVectorMap = Eigen::Map<RowVector<S>>;

// A flat buffer (parameters, gradients, optimizer moments). Eigen's allocator aligns it
// like every Eigen array, so vectorized sums over it do not depend on where it lands:
// the same model gives the same numbers in every process.
template <class S>
using Buffer = std::vector<S, Eigen::aligned_allocator<S>>;

// Sizes of the model; the defaults are the paper's.
struct Dims {
  int x = 58;                  // frame features
  int f1 = 48;                 // feature extractor layer 1 (and decoder layer f'1)
  int f2 = 32;                 // feature extractor layer 2: x''
  int z = 8;                   // latent
  int h = 32;                  // LSTM hidden
  int psi = 32;                // decoder layer psi
  bool decoder_uses_h = true;  // psi sees [z_t, h_{t-1}] (Chung et al.); false: z_t only
  // The last inputs_only columns of x are read, not reconstructed: steering controls that
  // come from outside the model (left out of the loss; their decoded values are unused).
  int inputs_only = 0;

  int enc_in() const { return f2 + h; }
  int psi_in() const { return z + (decoder_uses_h ? h : 0); }
  int lstm_in() const { return f2 + z; }
  int gates() const { return 4 * h; }
};

// Every tensor, in buffer order. Linear weights are [in x out] (y = x W + b); split inputs
// are row blocks (enc_w: the x'' rows, then the h rows). LSTM gate columns: i, f, g, o.
enum class Param : int {
  f1_w,
  f1_b,  // [x x f1], [f1]
  f2_w,
  f2_b,  // [f1 x f2], [f2]
  enc_w,
  enc_b,  // [(f2 + h) x 2z], [2z]: mu columns then sigma columns
  pri_w,
  pri_b,  // [h x 2z], [2z]
  psi_w,
  psi_b,  // [(z [+ h]) x psi], [psi]
  g1_w,
  g1_b,  // [psi x f1], [f1]   (f'1)
  g2_w,
  g2_b,  // [f1 x x], [x]      (f'2)
  lstm_wx,
  lstm_wh,
  lstm_b,  // [(f2 + z) x 4h], [h x 4h], [4h]
  count
};
constexpr int param_count = static_cast<int>(Param::count);

struct Tensor {
  const char* name;
  int rows;
  int cols;
  std::size_t offset;
};

class Layout {
 public:
  explicit Layout(const Dims& d) : dims_(d) {
    const int shapes[param_count][2] = {
        {d.x, d.f1},
        {1, d.f1},
        {d.f1, d.f2},
        {1, d.f2},
        {d.enc_in(), 2 * d.z},
        {1, 2 * d.z},
        {d.h, 2 * d.z},
        {1, 2 * d.z},
        {d.psi_in(), d.psi},
        {1, d.psi},
        {d.psi, d.f1},
        {1, d.f1},
        {d.f1, d.x},
        {1, d.x},
        {d.lstm_in(), d.gates()},
        {d.h, d.gates()},
        {1, d.gates()},
    };
    static const char* names[param_count] = {"f1.w",  "f1.b", "f2.w", "f2.b", "enc.w", "enc.b",   "prior.w", "prior.b", "psi.w",
                                             "psi.b", "g1.w", "g1.b", "g2.w", "g2.b",  "lstm.wx", "lstm.wh", "lstm.b"};
    std::size_t offset = 0;
    for (int p = 0; p < param_count; ++p) {
      tensors_[static_cast<std::size_t>(p)] = {names[p], shapes[p][0], shapes[p][1], offset};
      offset += static_cast<std::size_t>(shapes[p][0]) * static_cast<std::size_t>(shapes[p][1]);
    }
    size_ = offset;
  }
  const Dims& dims() const { return dims_; }
  std::size_t size() const { return size_; }
  const Tensor& operator[](Param p) const { return tensors_[static_cast<std::size_t>(p)]; }

 private:
  Dims dims_;
  std::array<Tensor, param_count> tensors_{};
  std::size_t size_ = 0;
};

// Named views of one buffer laid out by `Layout` (parameters, or their gradients).
template <class S>
struct Views {
  Views(const Layout& layout, S* data) : layout_(&layout), data_(data) {}
  MatrixMap<S> operator()(Param p) const {
    const Tensor& t = (*layout_)[p];
    return MatrixMap<S>(data_ + t.offset, t.rows, t.cols);
  }
  S* data() const { return data_; }

 private:
  const Layout* layout_;
  S* data_;
};

}  // namespace mtk::vrnn
