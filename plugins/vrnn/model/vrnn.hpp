#pragma once
// The VRNN of Murakami and Ikuzawa, forward and backward written by hand.
//
// Per step t, with x_t the standardized frame and (h, c) the LSTM state:
//   x''_t        = relu(f2(relu(f1(x_t))))                  feature extractor
//   mu_q, sig_q  = enc([x''_t, h_{t-1}])  (sigma: sigmoid)    q(z_t | x_<=t, z_<t)
//   mu_p, sig_p  = prior(h_{t-1})         (sigma: sigmoid)    p(z_t | x_<t, z_<t); N(0, I) at t = 0
//   z_t          = mu_q + sig_q * eps_t                        (training)
//   x~_t         = g2(relu(g1(relu(psi([z_t, h_{t-1}])))))     decoder
//   h_t, c_t     = LSTM([x''_t, z_t], h_{t-1}, c_{t-1})
// Loss: (sum_t |x~_t - x_t|^2 + beta * sum_t KL(q_t || p_t)) / batch.
//
// Scheduled sampling (parallel, Duckworth et al. 2019): the LSTM may read other frames
// than the encoder and the loss, `x_in` instead of `x`. The caller fills x_in with the
// model's own one-step predictions (decoded from the prior, as generation does: see
// predict_from_prior) for a share of the steps and real frames elsewhere; x_in is data
// (no gradient flows into the predictions). Without x_in the pass is the paper's.
//
// A tile of b sequences runs all T steps together, time-major (row t*b + i). Everything
// that does not depend on the recurrence is one matrix product over all T*b rows: the
// feature extractor and the x'' parts of the encoder and LSTM before the time loop; the
// prior, the decoder and the losses after it; and, in the backward pass, every weight
// gradient. Only the h- and z-dependent products stay inside the loop.
//
// The encoder and the LSTM read the same inputs (x'' and h_{t-1}), so their
// pre-activations sit side by side in one matrix [enc | gates] and each input takes one
// product with the joined weights [enc_w | lstm_w] (a copy made per run); likewise their
// gradients [denc | dgates]. That halves the number of small products in the loop.
// Every product with the weights on the right (in the loop: b rows each) goes through
// row_product, which reads the weights in place; the transposed weights the backward pass
// needs are copied once per run.

#include "layers.hpp"
#include "params.hpp"
#include "rng.hpp"

#include <cmath>
#include <functional>

namespace mtk::vrnn {

struct Config {
  Dims dims;
  // The paper: the prior at t = 0 is N(0, I). The PyTorch reference instead applies the
  // prior network to h = 0; false reproduces that.
  bool standard_first_prior = true;
};

// Every Linear layer of the model, bound to its weight and bias in the parameter buffer
// and to the same tensors in the gradient buffer (pass the parameters again as `grads`
// where no gradient is taken: generation, prediction). The LSTM's input product is a
// Linear over [x'', z]; its recurrent product has no bias and is read as lstm_wh.
template <class S>
struct Layers {
  Linear<S> f1, f2, enc, pri, psi, g1, g2, lstm_x;
};

template <class S>
Layers<S> bind_layers(const Views<S>& params, const Views<S>& grads) {
  auto bind = [&](Param weight, Param bias) -> Linear<S> { return {params(weight), params(bias), grads(weight), grads(bias)}; };
  return {bind(Param::f1_w, Param::f1_b),   bind(Param::f2_w, Param::f2_b),     bind(Param::enc_w, Param::enc_b),
          bind(Param::pri_w, Param::pri_b), bind(Param::psi_w, Param::psi_b),   bind(Param::g1_w, Param::g1_b),
          bind(Param::g2_w, Param::g2_b),   bind(Param::lstm_wx, Param::lstm_b)};
}

// x'' = relu(f2(relu(f1(x)))), rows at once, the hidden layer kept in a1 for backward.
template <class S, class X>
void extract(const Linear<S>& f1, const Linear<S>& f2, const X& x, Matrix<S>& a1, Matrix<S>& xf) {
  f1.forward(x, a1);
  relu(a1);
  f2.forward(a1, xf);
  relu(xf);
}

// x~ = f'2(relu(f'1(relu(psi([z, h]))))) (psi reads z alone unless the decoder uses h),
// rows at once, the hidden layers kept in d1, d2 for backward.
template <class S, class Z, class H, class Out>
void decode(const Linear<S>& psi, const Linear<S>& g1, const Linear<S>& g2, bool uses_h, const Z& z, const H& h, Matrix<S>& d1,
            Matrix<S>& d2, Out&& out) {
  if (uses_h)
    psi.forward(z, h, d1);
  else
    psi.forward(z, d1);
  relu(d1);
  g1.forward(d1, d2);
  relu(d2);
  g2.forward(d2, out);
}

struct TileLoss {
  double reconstruction = 0;  // sum of squared errors, times `scale`
  double kl = 0;              // sum of KL terms, times `scale` (not beta)
};

template <class S>
class TileTrainer {
 public:
  TileTrainer(const Layout& layout, int batch, int steps) : layout_(layout), b_(batch), t_(steps) {
    const Dims& d = layout.dims();
    const int n = b_ * t_;
    a1_.resize(n, d.f1), xf_.resize(n, d.f2), pre_.resize(n, 2 * d.z + d.gates());
    h_.resize(n + b_, d.h), c_.resize(n + b_, d.h), tanh_c_.resize(n, d.h), z_.resize(n, d.z);
    prior_.resize(n, 2 * d.z), d1_.resize(n, d.psi), d2_.resize(n, d.f1), xhat_.resize(n, d.x);
    dxhat_.resize(n, d.x), dd2_.resize(n, d.f1), dd1_.resize(n, d.psi), dz_.resize(n, d.z), dhp_.resize(n, d.h);
    dprior_.resize(n, 2 * d.z), dpre_.resize(n, 2 * d.z + d.gates()), dxf_.resize(n, d.f2), da1_.resize(n, d.f1);
    dh_.resize(b_, d.h), dc_.resize(b_, d.h), dz_step_.resize(b_, d.z);
    a1_in_.resize(n, d.f1), xf_in_.resize(n, d.f2), dxf_in_.resize(n, d.f2), da1_in_.resize(n, d.f1);
    wx_.resize(d.f2, 2 * d.z + d.gates()), wh_.resize(d.h, 2 * d.z + d.gates()), dw_.resize(d.f2 + d.h, 2 * d.z + d.gates());
    wh_t_.resize(2 * d.z + d.gates(), d.h), wz_t_.resize(d.gates(), d.z), wx_t_.resize(2 * d.z + d.gates(), d.f2);
  }

  int batch() const { return b_; }
  int steps() const { return t_; }

  // x [T*b x dims.x] and eps [T*b x dims.z], time-major. Adds scale * d(loss)/d(params)
  // to `grads` when `backward`; returns the two loss terms times `scale`.
  // x_in [T*b x dims.x]: what the LSTM reads instead of x (scheduled sampling), or null.
  TileLoss run(const S* params, S* grads, const Matrix<S>& x, const Matrix<S>& eps, S scale, S kl_weight, bool standard_first_prior,
               bool backward = true, const Matrix<S>* x_in = nullptr) {
    const Dims& d = layout_.dims();
    const int n = b_ * t_, b = b_, hd = d.h, zd = d.z;
    Views<S> p(layout_, const_cast<S*>(params));
    Views<S> g(layout_, grads ? grads : const_cast<S*>(params));
    auto [f1, f2, enc, pri, psi, g1, g2, lstm_x] = bind_layers(p, g);
    auto lstm_wz = lstm_x.w.bottomRows(zd);  // [z x 4h]
    const int e = 2 * zd;                    // the encoder's columns in [enc | gates]
    auto enc_pre = pre_.leftCols(e);
    auto gates_pre = pre_.rightCols(d.gates());
    auto d_enc = dpre_.leftCols(e);
    auto d_gates = dpre_.rightCols(d.gates());
    wx_ << enc.w.topRows(d.f2), lstm_x.w.topRows(d.f2);  // [f2 x (2z + 4h)]
    wh_ << enc.w.bottomRows(hd), p(Param::lstm_wh);      // [h x (2z + 4h)]

    // ---- forward, bulk before the loop
    extract(f1, f2, x, a1_, xf_);
    if (x_in) {
      extract(f1, f2, *x_in, a1_in_, xf_in_);
      row_product(xf_, wx_.leftCols(e), enc_pre);
      row_product(xf_in_, wx_.rightCols(d.gates()), gates_pre);
    } else {
      row_product(xf_, wx_, pre_);  // + h and z parts per step
    }
    enc_pre.rowwise() += enc.b.row(0);
    gates_pre.rowwise() += lstm_x.b.row(0);
    h_.topRows(b).setZero();
    c_.topRows(b).setZero();

    // ---- forward, the recurrence
    for (int t = 0; t < t_; ++t) {
      const int r = t * b;
      auto hp = h_.middleRows(r, b);
      row_product_add(hp, wh_, pre_.middleRows(r, b));
      auto enc_t = enc_pre.middleRows(r, b);
      gaussian_head(enc_t, zd);
      auto z_t = z_.middleRows(r, b);
      z_t = enc_t.leftCols(zd).array() + enc_t.rightCols(zd).array() * eps.middleRows(r, b).array();
      auto gates_t = gates_pre.middleRows(r, b);
      row_product_add(z_t, lstm_wz, gates_t);
      lstm_forward(gates_t, c_.middleRows(r, b), c_.middleRows(r + b, b), tanh_c_.middleRows(r, b), h_.middleRows(r + b, b), hd);
    }

    // ---- forward, bulk after the loop
    auto hp_all = h_.topRows(n);  // h_{t-1} of every row
    pri.forward(hp_all, prior_);
    gaussian_head(prior_, zd);
    if (standard_first_prior) {
      prior_.topRows(b).leftCols(zd).setZero();
      prior_.topRows(b).rightCols(zd).setOnes();
    }
    decode(psi, g1, g2, d.decoder_uses_h, z_, hp_all, d1_, d2_, xhat_);

    auto mq = enc_pre.leftCols(zd).array(), sq = enc_pre.rightCols(zd).array();
    auto mp = prior_.leftCols(zd).array(), sp = prior_.rightCols(zd).array();
    TileLoss loss;
    dxhat_ = xhat_ - x;
    if (d.inputs_only > 0) dxhat_.rightCols(d.inputs_only).setZero();
    loss.reconstruction = static_cast<double>(dxhat_.squaredNorm()) * static_cast<double>(scale);
    loss.kl = static_cast<double>((sp.log() - sq.log() + (sq.square() + (mq - mp).square()) / (2 * sp.square()) - S(0.5)).sum()) *
              static_cast<double>(scale);
    if (!backward) return loss;

    // ---- backward, bulk: decoder, prior, KL
    dxhat_ *= 2 * scale;
    g2.accumulate(d2_, dxhat_);
    g2.input_gradient(dxhat_, dd2_);
    relu_backward(d2_, dd2_);
    g1.accumulate(d1_, dd2_);
    g1.input_gradient(dd2_, dd1_);
    relu_backward(d1_, dd1_);
    if (d.decoder_uses_h) {
      psi.accumulate(z_, hp_all, dd1_);
      psi.input_gradient(dd1_, dz_, 0, zd);
      psi.input_gradient(dd1_, dhp_, zd, hd);
    } else {
      psi.accumulate(z_, dd1_);
      psi.input_gradient(dd1_, dz_, 0, zd);
      dhp_.setZero();
    }
    const S c = scale * kl_weight;
    auto diff = (mq - mp);
    auto inv_sp2 = sp.square().inverse();
    // KL(q || p) per element: log sp - log sq + (sq^2 + (mq - mp)^2) / (2 sp^2) - 1/2
    d_enc.leftCols(zd) = c * diff * inv_sp2;                                                    // d/d mu_q
    d_enc.rightCols(zd) = c * (sq * inv_sp2 - sq.inverse());                                    // d/d sigma_q
    dprior_.leftCols(zd) = -c * diff * inv_sp2;                                                 // d/d mu_p
    dprior_.rightCols(zd) = c * (sp.inverse() - (sq.square() + diff.square()) * inv_sp2 / sp);  // d/d sigma_p
    if (standard_first_prior) dprior_.topRows(b).setZero();
    gaussian_head_backward(prior_, dprior_, zd);
    pri.accumulate(hp_all, dprior_);
    const Matrix<S> pri_w_t = pri.w.transpose();
    row_product_add(dprior_, pri_w_t, dhp_);

    // ---- backward, the recurrence (t = T-1 .. 0)
    wh_t_ = wh_.transpose();      // [(2z + 4h) x h]
    wz_t_ = lstm_wz.transpose();  // [4h x z]
    dh_.setZero();                // gradient reaching h_t from the in-loop consumers of step t+1
    dc_.setZero();
    for (int t = t_ - 1; t >= 0; --t) {
      const int r = t * b;
      if (t + 1 < t_) dh_ += dhp_.middleRows(r + b, b);  // decoder and prior of step t+1 read h_t
      auto dgates_t = d_gates.middleRows(r, b);
      lstm_backward(gates_pre.middleRows(r, b), c_.middleRows(r, b), tanh_c_.middleRows(r, b), dh_, dc_, dgates_t, hd);
      row_product(dgates_t, wz_t_, dz_step_);
      dz_step_ += dz_.middleRows(r, b);
      auto denc_t = d_enc.middleRows(r, b);
      denc_t.leftCols(zd) += dz_step_;
      denc_t.rightCols(zd).array() += dz_step_.array() * eps.middleRows(r, b).array();
      gaussian_head_backward(enc_pre.middleRows(r, b), denc_t, zd);
      row_product(dpre_.middleRows(r, b), wh_t_, dh_);
    }

    // ---- backward, bulk: every weight touched inside the loop, then the extractor
    if (x_in) {
      dw_.topLeftCorner(d.f2, e).noalias() = xf_.transpose() * d_enc;
      dw_.topRightCorner(d.f2, d.gates()).noalias() = xf_in_.transpose() * d_gates;
    } else {
      dw_.topRows(d.f2).noalias() = xf_.transpose() * dpre_;
    }
    dw_.bottomRows(hd).noalias() = hp_all.transpose() * dpre_;
    enc.dw.topRows(d.f2) += dw_.topLeftCorner(d.f2, e);
    enc.dw.bottomRows(hd) += dw_.bottomLeftCorner(hd, e);
    lstm_x.dw.topRows(d.f2) += dw_.topRightCorner(d.f2, d.gates());
    g(Param::lstm_wh) += dw_.bottomRightCorner(hd, d.gates());
    enc.db.row(0) += d_enc.colwise().sum();
    lstm_x.db.row(0) += d_gates.colwise().sum();
    lstm_x.dw.bottomRows(zd).noalias() += z_.transpose() * d_gates;
    wx_t_ = wx_.transpose();  // [(2z + 4h) x f2]
    if (x_in) {
      row_product(d_enc, wx_t_.topRows(e), dxf_);
      row_product(d_gates, wx_t_.bottomRows(d.gates()), dxf_in_);
      relu_backward(xf_in_, dxf_in_);
      f2.accumulate(a1_in_, dxf_in_);
      f2.input_gradient(dxf_in_, da1_in_);
      relu_backward(a1_in_, da1_in_);
      f1.accumulate(*x_in, da1_in_);
    } else {
      row_product(dpre_, wx_t_, dxf_);
    }
    relu_backward(xf_, dxf_);
    f2.accumulate(a1_, dxf_);
    f2.input_gradient(dxf_, da1_);
    relu_backward(a1_, da1_);
    f1.accumulate(x, da1_);
    return loss;
  }

  const Matrix<S>& reconstruction() const { return xhat_; }

  // After a forward pass: the frames generation would have decoded at each step, from
  // z = mu_p + sigma_p * eps (eps [T*b x z]) and the pass's h_{t-1}, into `out` [T*b x x].
  // Overwrites the decoder's buffers: run no backward pass on that forward pass.
  void predict_from_prior(const S* params, const Matrix<S>& eps, Matrix<S>& out) {
    const Dims& d = layout_.dims();
    const int n = b_ * t_;
    Views<S> p(layout_, const_cast<S*>(params));
    const Layers<S> layers = bind_layers(p, p);
    auto hp_all = h_.topRows(n);
    z_ = prior_.leftCols(d.z).array() + prior_.rightCols(d.z).array() * eps.array();
    out.resize(n, d.x);
    decode(layers.psi, layers.g1, layers.g2, d.decoder_uses_h, z_, hp_all, d1_, d2_, out);
  }

 private:
  const Layout& layout_;
  int b_, t_;
  Matrix<S> a1_, xf_, pre_, h_, c_, tanh_c_, z_, prior_, d1_, d2_, xhat_;  // pre_: [enc | gates]
  Matrix<S> dxhat_, dd2_, dd1_, dz_, dhp_, dprior_, dpre_, dxf_, da1_, dh_, dc_, dz_step_;
  Matrix<S> wx_, wh_, dw_;                     // joined weights [enc | lstm] for x'' and h, and their gradient
  Matrix<S> wh_t_, wz_t_, wx_t_;               // wh_, the LSTM's z rows and wx_ transposed, for the backward pass
  Matrix<S> a1_in_, xf_in_, dxf_in_, da1_in_;  // the extractor on x_in (scheduled sampling)
};

// Sampling from the learned prior, feeding each decoded frame back in. Optionally primed:
// the first frames are given (real motion), and the recurrence reads them with z_t the
// posterior mean, as in training, before generation takes over.
template <class S>
class Generator {
 public:
  Generator(const Layout& layout, int count) : layout_(layout), n_(count) {
    const Dims& d = layout.dims();
    h_.setZero(n_, d.h), c_.setZero(n_, d.h), tanh_c_.resize(n_, d.h), z_.resize(n_, d.z), enc_.resize(n_, 2 * d.z);
    d1_.resize(n_, d.psi), d2_.resize(n_, d.f1), xhat_.resize(n_, d.x), a1_.resize(n_, d.f1), xf_.resize(n_, d.f2);
    gates_.resize(n_, d.gates()), c_next_.resize(n_, d.h);
  }

  // eps [n x T*z]: row i holds sequence i's noise, step after step. out [n x T*x].
  // prime [n x P*x]: row i holds the P frames sequence i starts after (not in `out`).
  // feed(t, frames), when given, may change each step's decoded frames [n x x] before they
  // are recorded and read back (steering writes its control columns there).
  void run(const S* params, const Matrix<S>& eps, int steps, bool standard_first_prior, Matrix<S>& out, const Matrix<S>* prime = nullptr,
           int prime_steps = 0, const std::function<void(int, Matrix<S>&)>* feed = nullptr) {
    const Dims& d = layout_.dims();
    Views<S> p(layout_, const_cast<S*>(params));
    // No gradients in generation: the gradient views just alias the parameters.
    const Layers<S> layers = bind_layers(p, p);
    const Linear<S>&f1 = layers.f1, &f2 = layers.f2, &g1 = layers.g1, &g2 = layers.g2, &enc = layers.enc;
    fuse(p);
    auto wx = p(Param::lstm_wx).topRows(d.f2);  // [f2 x 4h]
    const int ph = d.decoder_uses_h ? d.psi : 0;
    auto prior = from_h_.leftCols(2 * d.z);
    auto psi_from_h = from_h_.middleCols(2 * d.z, ph);
    auto gates_from_h = from_h_.rightCols(d.gates());
    auto psi_from_z = from_z_.leftCols(d.psi);
    auto gates_from_z = from_z_.rightCols(d.gates());
    out.resize(n_, static_cast<Eigen::Index>(steps) * d.x);
    h_.setZero();
    c_.setZero();
    if (!prime) prime_steps = 0;
    for (int t = 0; t < prime_steps; ++t) {
      multiply_h();
      xhat_ = prime->middleCols(static_cast<Eigen::Index>(t) * d.x, d.x);
      extract(f1, f2, xhat_, a1_, xf_);
      enc.forward(xf_, h_, enc_);
      z_ = enc_.leftCols(d.z);  // the posterior mean (sigma is not needed)
      multiply_z();
      recur(wx, gates_from_h, gates_from_z);
    }
    for (int t = 0; t < steps; ++t) {
      multiply_h();
      if (t == 0 && prime_steps == 0 && standard_first_prior) {
        prior.leftCols(d.z).setZero();
        prior.rightCols(d.z).setOnes();
      } else {
        gaussian_head(prior, d.z);
      }
      z_ = prior.leftCols(d.z).array() + prior.rightCols(d.z).array() * eps.middleCols(static_cast<Eigen::Index>(t) * d.z, d.z).array();
      multiply_z();
      // x~ = f'2(relu(f'1(relu(psi([z, h]))))), psi's bias in from_h_ or from_z_.
      d1_ = psi_from_z;
      if (ph) d1_ += psi_from_h;
      relu(d1_);
      g1.forward(d1_, d2_);
      relu(d2_);
      g2.forward(d2_, xhat_);
      if (feed) (*feed)(t, xhat_);
      out.middleCols(static_cast<Eigen::Index>(t) * d.x, d.x) = xhat_;
      extract(f1, f2, xhat_, a1_, xf_);
      recur(wx, gates_from_h, gates_from_z);
    }
  }

 private:
  // Every product of h_{t-1} in one: [prior | psi's h rows | LSTM recurrence], and of z_t:
  // [psi's z rows | LSTM's z rows], with the biases (fewer, larger products per step).
  void fuse(const Views<S>& p) {
    const Dims& d = layout_.dims();
    const int ph = d.decoder_uses_h ? d.psi : 0;
    auto psi_w = p(Param::psi_w);
    wh_.resize(d.h, 2 * d.z + ph + d.gates());
    bh_.resize(1, wh_.cols());
    wh_.leftCols(2 * d.z) = p(Param::pri_w);
    bh_.leftCols(2 * d.z) = p(Param::pri_b);
    if (ph) {
      wh_.middleCols(2 * d.z, ph) = psi_w.bottomRows(d.h);
      bh_.middleCols(2 * d.z, ph) = p(Param::psi_b);
    }
    wh_.rightCols(d.gates()) = p(Param::lstm_wh);
    bh_.rightCols(d.gates()) = p(Param::lstm_b);
    wz_.resize(d.z, d.psi + d.gates());
    wz_.leftCols(d.psi) = psi_w.topRows(d.z);
    wz_.rightCols(d.gates()) = p(Param::lstm_wx).bottomRows(d.z);
    // With psi reading z alone, its bias goes with the z product.
    bz_.setZero(1, wz_.cols());
    if (!ph) bz_.leftCols(d.psi) = p(Param::psi_b);
    from_h_.resize(n_, wh_.cols());
    from_z_.resize(n_, wz_.cols());
  }
  void multiply_h() {
    row_product(h_, wh_, from_h_);
    from_h_.rowwise() += bh_.row(0);
  }
  void multiply_z() {
    row_product(z_, wz_, from_z_);
    from_z_.rowwise() += bz_.row(0);
  }
  // h, c <- LSTM([x'', z], h, c) with x'' in xf_; the z and h parts already multiplied.
  template <class Wx, class GH, class GZ>
  void recur(const Wx& wx, const GH& gates_from_h, const GZ& gates_from_z) {
    row_product(xf_, wx, gates_);
    gates_ += gates_from_h + gates_from_z;
    lstm_forward(gates_, c_, c_next_, tanh_c_, h_, layout_.dims().h);
    c_.swap(c_next_);
  }

  const Layout& layout_;
  int n_;
  Matrix<S> wh_, bh_, wz_, bz_, from_h_, from_z_;
  Matrix<S> h_, c_, tanh_c_, z_, enc_, d1_, d2_, xhat_, a1_, xf_, gates_, c_next_;
};

// Glorot-uniform weights, zero biases, LSTM forget-gate bias 1: a standard start.
template <class S>
void initialize(const Layout& layout, S* params, Random& rng) {
  Views<S> p(layout, params);
  for (int i = 0; i < param_count; ++i) {
    auto m = p(static_cast<Param>(i));
    const Tensor& t = layout[static_cast<Param>(i)];
    if (t.rows == 1) {
      m.setZero();
      continue;
    }
    const double limit = std::sqrt(6.0 / (t.rows + t.cols));
    for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<S>((2 * rng.uniform() - 1) * limit);
  }
  const int h = layout.dims().h;
  p(Param::lstm_b).middleCols(h, h).setOnes();
}

}  // namespace mtk::vrnn
