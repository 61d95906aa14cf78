#pragma once
// Adam (Kingma and Ba) over the flat parameter buffer; its moments have the same layout.

#include "params.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

namespace mtk::vrnn {

template <class S>
struct Adam {
  double learning_rate = 1e-3, beta1 = 0.9, beta2 = 0.999, epsilon = 1e-8;
  Buffer<S> m, v;  // first and second moments
  std::uint64_t steps = 0;

  void step(Buffer<S>& params, const Buffer<S>& grads) {
    if (m.size() != params.size()) m.assign(params.size(), S(0)), v.assign(params.size(), S(0));
    ++steps;
    const S b1 = static_cast<S>(beta1), b2 = static_cast<S>(beta2);
    const S correction1 = static_cast<S>(1 - std::pow(beta1, static_cast<double>(steps)));
    const S correction2 = static_cast<S>(1 - std::pow(beta2, static_cast<double>(steps)));
    const S rate = static_cast<S>(learning_rate) / correction1;
    const S eps = static_cast<S>(epsilon);
    using Array = Eigen::Array<S, Eigen::Dynamic, 1>;
    Eigen::Map<Array> p(params.data(), static_cast<Eigen::Index>(params.size()));
    Eigen::Map<const Array> g(grads.data(), static_cast<Eigen::Index>(grads.size()));
    Eigen::Map<Array> mm(m.data(), static_cast<Eigen::Index>(m.size())), vv(v.data(), static_cast<Eigen::Index>(v.size()));
    mm = b1 * mm + (1 - b1) * g;
    vv = b2 * vv + (1 - b2) * g.square();
    p -= rate * mm / ((vv / correction2).sqrt() + eps);
  }
};

}  // namespace mtk::vrnn
