// The hand-written VRNN against finite differences (double) and the PyTorch reference.
#include "model/vrnn.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <random>

namespace mtk::vrnn {
namespace {

template <class S>
Matrix<S> random_matrix(int rows, int cols, std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0, scale);
  Matrix<S> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<S>(n(rng));
  return m;
}

// Central differences of f around the buffer, against `analytic`, at every index in `which`.
template <class B, class F>
double worst_relative_error(B& buffer, const B& analytic, const std::vector<std::size_t>& which, F&& f) {
  double worst = 0;
  for (std::size_t i : which) {
    // h balances truncation (h^2) against round-off (eps |loss| / h) for losses of ~100.
    const double h = 1e-5, keep = buffer[i];
    buffer[i] = keep + h;
    double up = f();
    buffer[i] = keep - h;
    double down = f();
    buffer[i] = keep;
    double numeric = (up - down) / (2 * h);
    double err = std::abs(numeric - analytic[i]) / std::max(1e-6, std::abs(numeric) + std::abs(analytic[i]));
    if (err > 1e-6 && std::getenv("VRNN_DEBUG")) std::printf("index %zu numeric %.10g analytic %.10g\n", i, numeric, analytic[i]);
    worst = std::max(worst, err);
  }
  return worst;
}

// --- row_product, the model's products with the weights on the right

// row_product against Eigen's product on blocks of larger matrices (strided rows), at
// every remainder: rows past the 8/4/2/1 blocks, columns past whole and half packets.
template <class S>
void check_row_product(double tolerance) {
  std::mt19937 rng(7);
  for (int rows : {1, 2, 3, 5, 8, 13, 16, 36})
    for (int inner : {1, 7, 16, 33})
      for (int cols : {1, 3, 4, 8, 12, 16, 17, 31, 32, 40, 67}) {
        Matrix<S> x_big = random_matrix<S>(rows + 2, inner + 3, rng), w_big = random_matrix<S>(inner + 1, cols + 5, rng);
        Matrix<S> y_big = random_matrix<S>(rows + 1, cols + 4, rng), start = y_big;
        auto x = x_big.block(1, 2, rows, inner);
        auto w = w_big.block(1, 3, inner, cols);
        auto y = y_big.block(1, 1, rows, cols);
        Matrix<S> expected = x * w;
        row_product(x, w, y);
        EXPECT_LE((y - expected).cwiseAbs().maxCoeff(), tolerance * inner) << rows << " x " << inner << " x " << cols;
        Matrix<S> before = y;
        row_product_add(x, w, y);
        EXPECT_LE((y - (before + x * w)).cwiseAbs().maxCoeff(), tolerance * inner) << rows << " x " << inner << " x " << cols;
        // Nothing outside the block is touched.
        y_big.block(1, 1, rows, cols) = start.block(1, 1, rows, cols);
        EXPECT_EQ(y_big, start) << rows << " x " << inner << " x " << cols;
      }
}
TEST(VrnnRowProduct, FloatMatchesEigenAtEveryRemainder) { check_row_product<float>(1e-5); }
TEST(VrnnRowProduct, DoubleMatchesEigenAtEveryRemainder) { check_row_product<double>(1e-13); }

// --- each layer on its own, in double

TEST(VrnnLayers, LinearGradientsMatchFiniteDifferences) {
  std::mt19937 rng(1);
  std::vector<double> buffer(5 * 3 + 3), grads(buffer.size(), 0.0);
  for (double& v : buffer) v = std::normal_distribution<double>()(rng);
  Matrix<double> x = random_matrix<double>(4, 5, rng), weights = random_matrix<double>(4, 3, rng);
  auto layer = [&](std::vector<double>& p, std::vector<double>& g) {
    return Linear<double>{MatrixMap<double>(p.data(), 5, 3), MatrixMap<double>(p.data() + 15, 1, 3), MatrixMap<double>(g.data(), 5, 3),
                          MatrixMap<double>(g.data() + 15, 1, 3)};
  };
  auto loss = [&] {
    std::vector<double> unused(buffer.size());
    Matrix<double> y(4, 3);
    layer(buffer, unused).forward(x, y);
    return (y.array() * weights.array()).sum();
  };
  Linear<double> l = layer(buffer, grads);
  l.accumulate(x, weights);  // dy = weights
  std::vector<std::size_t> all(buffer.size());
  std::iota(all.begin(), all.end(), 0);
  EXPECT_LT(worst_relative_error(buffer, grads, all, loss), 1e-7);
  // dx = dy W^T against differences in x
  Matrix<double> dx(4, 5);
  l.input_gradient(weights, dx);
  std::vector<double> xs(x.data(), x.data() + x.size()), dxs(dx.data(), dx.data() + dx.size());
  std::vector<std::size_t> every_x(xs.size());
  std::iota(every_x.begin(), every_x.end(), 0);
  EXPECT_LT(worst_relative_error(xs, dxs, every_x,
                                 [&] {
                                   Matrix<double> xx = Eigen::Map<Matrix<double>>(xs.data(), 4, 5), y(4, 3);
                                   std::vector<double> unused(buffer.size());
                                   layer(buffer, unused).forward(xx, y);
                                   return (y.array() * weights.array()).sum();
                                 }),
            1e-7);
}

TEST(VrnnLayers, LstmCellGradientsMatchFiniteDifferences) {
  std::mt19937 rng(2);
  const int n = 3, h = 4;
  Matrix<double> pre = random_matrix<double>(n, 4 * h, rng), c_prev = random_matrix<double>(n, h, rng);
  Matrix<double> wh = random_matrix<double>(n, h, rng), wc = random_matrix<double>(n, h, rng);
  auto loss = [&](const Matrix<double>& p, const Matrix<double>& cp) {
    Matrix<double> gates = p, c(n, h), tc(n, h), hh(n, h);
    lstm_forward(gates, cp, c, tc, hh, h);
    return (hh.array() * wh.array()).sum() + (c.array() * wc.array()).sum();
  };
  Matrix<double> gates = pre, c(n, h), tc(n, h), hh(n, h), dgates(n, 4 * h);
  lstm_forward(gates, c_prev, c, tc, hh, h);
  Matrix<double> dc = wc;  // dL/dc_t from the c term
  lstm_backward(gates, c_prev, tc, wh, dc, dgates, h);
  for (int k = 0; k < pre.size(); ++k) {
    Matrix<double> up = pre, down = pre;
    up.data()[k] += 1e-6, down.data()[k] -= 1e-6;
    EXPECT_NEAR((loss(up, c_prev) - loss(down, c_prev)) / 2e-6, dgates.data()[k], 1e-7);
  }
  for (int k = 0; k < c_prev.size(); ++k) {
    Matrix<double> up = c_prev, down = c_prev;
    up.data()[k] += 1e-6, down.data()[k] -= 1e-6;
    EXPECT_NEAR((loss(pre, up) - loss(pre, down)) / 2e-6, dc.data()[k], 1e-7);
  }
}

TEST(VrnnLayers, GaussianHeadAndReluGradients) {
  std::mt19937 rng(3);
  Matrix<double> pre = random_matrix<double>(3, 4, rng), w = random_matrix<double>(3, 4, rng);
  auto loss = [&](Matrix<double> p) {
    gaussian_head(p, 2);
    relu(p);
    return (p.array() * w.array()).sum();
  };
  Matrix<double> out = pre;
  gaussian_head(out, 2);
  Matrix<double> after_relu = out;
  relu(after_relu);
  Matrix<double> d = w;
  relu_backward(after_relu, d);
  gaussian_head_backward(out, d, 2);
  for (int k = 0; k < pre.size(); ++k) {
    Matrix<double> up = pre, down = pre;
    up.data()[k] += 1e-6, down.data()[k] -= 1e-6;
    EXPECT_NEAR((loss(up) - loss(down)) / 2e-6, d.data()[k], 1e-7);
  }
}

// --- the whole loss, in double, both prior conventions and decoder variants

// `scheduled`: the LSTM reads other frames than the encoder and the loss (held as data).
void check_whole_loss(Dims dims, bool standard_first_prior, double kl_weight, bool scheduled = false) {
  Layout layout(dims);
  Buffer<double> params(layout.size()), grads(layout.size(), 0.0);
  Random init(11);
  initialize(layout, params.data(), init);
  std::mt19937 rng(4);
  for (double& p : params) p += 0.1 * std::normal_distribution<double>()(rng);  // off the zero biases
  const int b = 3, steps = 5;
  Matrix<double> x = random_matrix<double>(b * steps, dims.x, rng), eps = random_matrix<double>(b * steps, dims.z, rng);
  const Matrix<double> x_in = random_matrix<double>(b * steps, dims.x, rng);
  const Matrix<double>* in = scheduled ? &x_in : nullptr;
  TileTrainer<double> trainer(layout, b, steps);
  const double scale = 1.0 / 7;
  trainer.run(params.data(), grads.data(), x, eps, scale, kl_weight, standard_first_prior, true, in);
  auto loss = [&] {
    TileLoss l = trainer.run(params.data(), nullptr, x, eps, scale, kl_weight, standard_first_prior, false, in);
    return l.reconstruction + kl_weight * l.kl;
  };
  // Every tensor, a spread of entries in each.
  std::vector<std::size_t> which;
  for (int p = 0; p < param_count; ++p) {
    const Tensor& t = layout[static_cast<Param>(p)];
    const std::size_t size = static_cast<std::size_t>(t.rows * t.cols);
    for (std::size_t k = 0; k < size; k += std::max<std::size_t>(1, size / 12)) which.push_back(t.offset + k);
  }
  EXPECT_LT(worst_relative_error(params, grads, which, loss), 1e-6);
}

TEST(VrnnModel, WholeLossGradientMatchesFiniteDifferences) {
  Dims small;
  small.x = 7, small.f1 = 6, small.f2 = 5, small.z = 3, small.h = 4, small.psi = 5;
  check_whole_loss(small, true, 1.0);
  check_whole_loss(small, false, 0.3);
  small.decoder_uses_h = false;
  check_whole_loss(small, true, 1.0);
  check_whole_loss(Dims{}, false, 1.0);      // the paper's sizes
  check_whole_loss(small, true, 0.5, true);  // scheduled sampling: the LSTM reads other frames
  small.decoder_uses_h = true;
  small.inputs_only = 2;  // steering controls: read, not reconstructed
  check_whole_loss(small, true, 0.75);
}

TEST(VrnnModel, ControlColumnsAreReadButLeftOutOfTheReconstruction) {
  // The loss is the squared error of the other columns alone, and the controls still
  // steer it: other control values change the loss through what the model reads.
  Dims dims;
  dims.x = 7, dims.f1 = 6, dims.f2 = 5, dims.z = 3, dims.h = 4, dims.psi = 5, dims.inputs_only = 3;
  Layout layout(dims);
  Buffer<double> params(layout.size());
  Random init(5);
  initialize(layout, params.data(), init);
  std::mt19937 rng(2);
  const int b = 2, steps = 4;
  Matrix<double> x = random_matrix<double>(b * steps, dims.x, rng);
  const Matrix<double> eps = random_matrix<double>(b * steps, dims.z, rng);
  TileTrainer<double> trainer(layout, b, steps);
  const TileLoss loss = trainer.run(params.data(), nullptr, x, eps, 1.0, 1.0, true, false);
  const Matrix<double> error = trainer.reconstruction() - x;
  EXPECT_NEAR(loss.reconstruction, error.leftCols(dims.x - dims.inputs_only).squaredNorm(), 1e-12);
  EXPECT_GT(error.rightCols(dims.inputs_only).squaredNorm(), 1e-3);  // not counted, though not reproduced
  x.rightCols(dims.inputs_only).array() += 1.0;
  const TileLoss moved = trainer.run(params.data(), nullptr, x, eps, 1.0, 1.0, true, false);
  EXPECT_GT(std::abs(moved.reconstruction - loss.reconstruction), 1e-6);
}

TEST(VrnnModel, ScheduledSamplingOfRealFramesIsTeacherForcing) {
  // The LSTM reading the real frames through the second path gives the teacher-forced
  // loss and gradient (to rounding: the products are blocked differently).
  Dims dims;
  dims.x = 7, dims.f1 = 6, dims.f2 = 5, dims.z = 3, dims.h = 4, dims.psi = 5;
  Layout layout(dims);
  Buffer<double> params(layout.size()), plain(layout.size(), 0.0), sampled(layout.size(), 0.0);
  Random init(3);
  initialize(layout, params.data(), init);
  std::mt19937 rng(9);
  const int b = 2, steps = 6;
  const Matrix<double> x = random_matrix<double>(b * steps, dims.x, rng), eps = random_matrix<double>(b * steps, dims.z, rng);
  TileTrainer<double> trainer(layout, b, steps);
  const TileLoss a = trainer.run(params.data(), plain.data(), x, eps, 1.0, 1.0, true);
  const TileLoss c = trainer.run(params.data(), sampled.data(), x, eps, 1.0, 1.0, true, true, &x);
  EXPECT_NEAR(a.reconstruction, c.reconstruction, 1e-12 * a.reconstruction);
  EXPECT_NEAR(a.kl, c.kl, 1e-12 * std::max(1.0, a.kl));
  for (std::size_t i = 0; i < plain.size(); ++i) EXPECT_NEAR(plain[i], sampled[i], 1e-12 * (1 + std::abs(plain[i]))) << i;
  // And the model's own predictions differ from the real frames: the path is exercised.
  trainer.run(params.data(), nullptr, x, eps, 1.0, 1.0, true, false);
  Matrix<double> predicted;
  trainer.predict_from_prior(params.data(), eps, predicted);
  EXPECT_EQ(predicted.rows(), x.rows());
  EXPECT_GT((predicted - x).norm(), 0.1);
}

// --- parity with the PyTorch reference (../shared/fixtures/vrnn_parity_pytorch.json)

struct Fixture {
  nlohmann::json json;
  int b = 0, t = 0;
};

const Fixture* fixture() {
  static std::optional<Fixture> f = []() -> std::optional<Fixture> {
    std::filesystem::path path = std::filesystem::path(MTK_SHARED_DATA).parent_path() / "fixtures" / "vrnn_parity_pytorch.json";
    std::ifstream in(path);
    if (!in) return std::nullopt;
    Fixture fx;
    in >> fx.json;
    fx.b = fx.json["dims"]["B"];
    fx.t = fx.json["dims"]["T"];
    return fx;
  }();
  return f ? &*f : nullptr;
}

// PyTorch tensors -> our layout: Linear weights transposed, mu/sigma heads side by side,
// the LSTM's two biases summed.
template <class S>
Buffer<S> load_params(const Layout& layout, const nlohmann::json& p) {
  Buffer<S> out(layout.size());
  Views<S> v(layout, out.data());
  auto weight = [&](const std::string& name, int rows, int cols) {  // torch [out x in] -> [in x out]
    Matrix<S> m(cols, rows);
    const auto& data = p[name];
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) m(c, r) = static_cast<S>(data[static_cast<std::size_t>(r * cols + c)].get<double>());
    return m;
  };
  auto bias = [&](const std::string& name, int n) {
    RowVector<S> b(n);
    for (int i = 0; i < n; ++i) b(i) = static_cast<S>(p[name][static_cast<std::size_t>(i)].get<double>());
    return b;
  };
  const Dims& d = layout.dims();
  v(Param::f1_w) = weight("f1.weight", d.f1, d.x), v(Param::f1_b) = bias("f1.bias", d.f1);
  v(Param::f2_w) = weight("f2.weight", d.f2, d.f1), v(Param::f2_b) = bias("f2.bias", d.f2);
  v(Param::enc_w) << weight("enc_mu.weight", d.z, d.enc_in()), weight("enc_sd.weight", d.z, d.enc_in());
  v(Param::enc_b) << bias("enc_mu.bias", d.z), bias("enc_sd.bias", d.z);
  v(Param::pri_w) << weight("pri_mu.weight", d.z, d.h), weight("pri_sd.weight", d.z, d.h);
  v(Param::pri_b) << bias("pri_mu.bias", d.z), bias("pri_sd.bias", d.z);
  v(Param::psi_w) = weight("psi.weight", d.psi, d.psi_in()), v(Param::psi_b) = bias("psi.bias", d.psi);
  v(Param::g1_w) = weight("g1.weight", d.f1, d.psi), v(Param::g1_b) = bias("g1.bias", d.f1);
  v(Param::g2_w) = weight("g2.weight", d.x, d.f1), v(Param::g2_b) = bias("g2.bias", d.x);
  v(Param::lstm_wx) = weight("rnn.weight_ih", d.gates(), d.lstm_in());
  v(Param::lstm_wh) = weight("rnn.weight_hh", d.gates(), d.h);
  v(Param::lstm_b) = bias("rnn.bias_ih", d.gates()) + bias("rnn.bias_hh", d.gates());
  return out;
}

// Batch-major [B, T, k] -> time-major rows t*B + i.
template <class S>
Matrix<S> time_major(const nlohmann::json& data, int b, int t, int k) {
  Matrix<S> m(b * t, k);
  for (int i = 0; i < b; ++i)
    for (int s = 0; s < t; ++s)
      for (int c = 0; c < k; ++c) m(s * b + i, c) = static_cast<S>(data[static_cast<std::size_t>((i * t + s) * k + c)].get<double>());
  return m;
}

double relative_difference(const Matrix<double>& ours, const Matrix<double>& theirs) {
  return (ours - theirs).cwiseAbs().maxCoeff() / std::max(1e-30, theirs.cwiseAbs().maxCoeff());
}

template <class S>
void check_parity(double tolerance) {
  const Fixture* fx = fixture();
  if (!fx) GTEST_SKIP() << "../shared/fixtures/vrnn_parity_pytorch.json not present";
  Dims dims;  // the fixture uses the paper's sizes, decoder on h
  Layout layout(dims);
  Buffer<S> params = load_params<S>(layout, fx->json["params"]);
  Buffer<S> grads(layout.size(), S(0));
  Matrix<S> x = time_major<S>(fx->json["x"], fx->b, fx->t, dims.x), eps = time_major<S>(fx->json["eps"], fx->b, fx->t, dims.z);
  TileTrainer<S> trainer(layout, fx->b, fx->t);
  // The reference applies the prior network at t = 0 too.
  TileLoss loss = trainer.run(params.data(), grads.data(), x, eps, S(1) / S(fx->b), S(1), false);
  const double ref_loss = fx->json["loss"], ref_rec = fx->json["rec"], ref_kl = fx->json["kl"];
  EXPECT_NEAR(loss.reconstruction + loss.kl, ref_loss, tolerance * ref_loss);
  EXPECT_NEAR(loss.reconstruction, ref_rec, tolerance * ref_rec);
  EXPECT_NEAR(loss.kl, ref_kl, tolerance * ref_kl);
  // Gradients, tensor by tensor, in the reference's layout.
  Views<S> g(layout, grads.data());
  Buffer<double> gd(grads.begin(), grads.end());
  Layout l2(dims);
  Buffer<double> ref = load_params<double>(l2, fx->json["grads"]);
  Views<double> r(l2, ref.data());
  Views<double> ours(l2, gd.data());
  for (int p = 0; p < param_count; ++p) {
    Param param = static_cast<Param>(p);
    Matrix<double> expected = r(param), got = ours(param);
    if (param == Param::lstm_b) expected /= 2;  // both reference biases have this gradient; we summed them
    EXPECT_LT(relative_difference(got, expected), tolerance) << layout[param].name;
  }
  // Generation with the fixture's noise.
  const int n = 2, steps = static_cast<int>(fx->json["gen_eps"].size()) / (n * dims.z);
  Matrix<S> gen_eps(n, steps * dims.z), out;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < steps * dims.z; ++k)
      gen_eps(i, k) = static_cast<S>(fx->json["gen_eps"][static_cast<std::size_t>(i * steps * dims.z + k)].get<double>());
  Generator<S> generator(layout, n);
  generator.run(params.data(), gen_eps, steps, false, out);
  Matrix<double> expected(n, steps * dims.x);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < steps * dims.x; ++k)
      expected(i, k) = fx->json["gen_out"][static_cast<std::size_t>(i * steps * dims.x + k)].get<double>();
  EXPECT_LT(relative_difference(out.template cast<double>(), expected), tolerance);
}

TEST(VrnnParity, FloatMatchesPyTorch) { check_parity<float>(1e-4); }
TEST(VrnnParity, DoubleMatchesPyTorch) { check_parity<double>(1e-5); }

}  // namespace
}  // namespace mtk::vrnn
