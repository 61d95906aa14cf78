#pragma once
// The VRNN's building blocks, each a few views into the parameter buffer with forward and
// backward side by side. Activations are batch-major: one row per sample, so a layer
// applied to every time step of a tile at once is one matrix product.

#include "params.hpp"
#include "row_product.hpp"

#include <Eigen/Core>

#include <type_traits>

namespace mtk::vrnn {

// y = x W + b.   x [n x in], W [in x out], b [1 x out], y [n x out]
// Products with the weights on the right go through row_product (row-major weights read
// in place: 1.4-3x Eigen's product at these sizes, whether for the few rows of one step or
// all T*b rows of a tile); weight gradients (x^T dy) stay Eigen's.
template <class S>
struct Linear {
  MatrixMap<S> w, b;    // parameters
  MatrixMap<S> dw, db;  // their gradients (accumulated)

  template <class X, class Y>
  void forward(const X& x, Y&& y) const {
    row_product(x, w, y);
    y.rowwise() += b.row(0);
  }
  // y = x W + b for an input made of two blocks side by side: [x1, x2] W = x1 W_top + x2 W_bottom.
  template <class X1, class X2, class Y>
  void forward(const X1& x1, const X2& x2, Y&& y) const {
    row_product(x1, w.topRows(x1.cols()), y);
    row_product_add(x2, w.bottomRows(x2.cols()), y);
    y.rowwise() += b.row(0);
  }
  // dW += x^T dy, db += sum of rows of dy.   dy [n x out]
  template <class X, class DY>
  void accumulate(const X& x, const DY& dy) {
    dw.noalias() += x.transpose() * dy;
    db.row(0) += dy.colwise().sum();
  }
  template <class X1, class X2, class DY>
  void accumulate(const X1& x1, const X2& x2, const DY& dy) {
    dw.topRows(x1.cols()).noalias() += x1.transpose() * dy;
    dw.bottomRows(x2.cols()).noalias() += x2.transpose() * dy;
    db.row(0) += dy.colwise().sum();
  }
  // dx = dy W^T (rows [first, first + count) of W: the gradient of one input block).
  // W's rows are copied transposed (in x out values, against n x in x out multiply-adds).
  template <class DY, class DX>
  void input_gradient(const DY& dy, DX&& dx, int first = 0, int count = -1) const {
    if (count < 0) count = static_cast<int>(w.rows()) - first;
    const Matrix<S> w_t = w.middleRows(first, count).transpose();
    row_product(dy, w_t, dx);
  }
};

// y = max(x, 0) in place; backward masks by the output.
template <class M>
void relu(M&& m) {
  m = m.cwiseMax(typename std::decay_t<M>::Scalar(0));
}
template <class Y, class D>
void relu_backward(const Y& y, D&& d) {
  d.array() = (y.array() > 0).select(d.array(), typename std::decay_t<D>::Scalar(0));
}

// Gaussian head: pre [n x 2k] -> mu = pre[:, :k], sigma = sigmoid(pre[:, k:]), in place.
template <class M>
void gaussian_head(M&& pre, int k) {
  pre.rightCols(k) = pre.rightCols(k).array().logistic();
}
// d_pre[:, k:] = d_sigma * sigma (1 - sigma); d_pre[:, :k] = d_mu. `d` holds [d_mu, d_sigma].
template <class Y, class D>
void gaussian_head_backward(const Y& out, D&& d, int k) {
  auto sigma = out.rightCols(k).array();
  d.rightCols(k) = d.rightCols(k).array() * sigma * (1 - sigma);
}

// LSTM cell, PyTorch gate order i, f, g, o.
//   gates [n x 4h]: pre-activations in, activations out; c = f c_prev + i g; h = o tanh(c)
template <class G, class C0, class C, class T, class H>
void lstm_forward(G&& gates, const C0& c_prev, C&& c, T&& tanh_c, H&& h, int hidden) {
  gates.leftCols(2 * hidden) = gates.leftCols(2 * hidden).array().logistic();                  // i, f
  gates.middleCols(2 * hidden, hidden) = gates.middleCols(2 * hidden, hidden).array().tanh();  // g
  gates.rightCols(hidden) = gates.rightCols(hidden).array().logistic();                        // o
  auto i = gates.leftCols(hidden).array();
  auto f = gates.middleCols(hidden, hidden).array();
  auto g = gates.middleCols(2 * hidden, hidden).array();
  auto o = gates.rightCols(hidden).array();
  c = f * c_prev.array() + i * g;
  tanh_c = c.array().tanh();
  h = o * tanh_c.array();
}

// Given dh and dc (the gradient reaching c_t from step t+1), writes the gate
// pre-activation gradients and turns dc into the gradient of c_{t-1}.
template <class G, class C0, class T, class DH, class DC, class DG>
void lstm_backward(const G& gates, const C0& c_prev, const T& tanh_c, const DH& dh, DC&& dc, DG&& dgates, int hidden) {
  auto i = gates.leftCols(hidden).array();
  auto f = gates.middleCols(hidden, hidden).array();
  auto g = gates.middleCols(2 * hidden, hidden).array();
  auto o = gates.rightCols(hidden).array();
  auto tc = tanh_c.array();
  dc = dc.array() + dh.array() * o * (1 - tc * tc);
  dgates.leftCols(hidden) = dc.array() * g * i * (1 - i);
  dgates.middleCols(hidden, hidden) = dc.array() * c_prev.array() * f * (1 - f);
  dgates.middleCols(2 * hidden, hidden) = dc.array() * i * (1 - g * g);
  dgates.rightCols(hidden) = dh.array() * tc * o * (1 - o);
  dc = dc.array() * f;
}

}  // namespace mtk::vrnn
