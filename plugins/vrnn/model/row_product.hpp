#pragma once
// y = x w or y += x w, every operand row-major: the VRNN's products with the weights on
// the right, for the few rows of one recurrence step as for all rows of a tile.
//
// Why not Eigen's product: at 1-36 rows a general product spends a third of its time
// packing w into panels, once per call, and the recurrence calls it with the same weights
// at every step (at 1-2k rows it still measured 1.4-3x slower on these small widths).
// A row-major w already is a panel layout: the columns [c, c + P) of row k
// are one packet. So each block of y is R rows by V packets of accumulators, fed by one
// load of w and one broadcast of x per inner index, with nothing copied.

#include <Eigen/Core>

#include <type_traits>  // std::decay_t

namespace mtk::vrnn {

namespace row_product_detail {

// Packets such as __m256 as template arguments lose their alignment attribute, which is
// harmless here (they are loaded and stored unaligned); GCC warns at every instantiation.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif

// The accumulators must stay in registers: the loops over them are unrolled whole.
#if defined(__clang__)
#define MTK_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define MTK_UNROLL _Pragma("GCC unroll 16")
#else
#define MTK_UNROLL
#endif

using Index = Eigen::Index;

// y[R x V*n] (+)= x[R x inner] w[inner x V*n], with n the width of packet P; strides in
// elements. A narrow block (R*V < 8) would wait on the latency of its few accumulators, so
// it keeps U sets of them over interleaved inner indices and adds them at the end.
template <int R, int V, bool Add, class P, class S>
inline void block(const S* x, Index xs, const S* w, Index ws, S* y, Index ys, Index inner) {
  using namespace Eigen::internal;
  constexpr int n = unpacket_traits<P>::size;
  constexpr int U = R * V >= 8 ? 1 : 8 / (R * V);
  P acc[U][R][V];
  MTK_UNROLL for (int u = 0; u < U; ++u) MTK_UNROLL for (int r = 0; r < R; ++r) MTK_UNROLL for (int v = 0; v < V; ++v) acc[u][r][v] =
      Add && u == 0 ? ploadu<P>(y + r * ys + v * n) : pset1<P>(S(0));
  auto step = [&](P(&a)[R][V], Index k) {
    P wk[V];
    MTK_UNROLL for (int v = 0; v < V; ++v) wk[v] = ploadu<P>(w + k * ws + v * n);
    MTK_UNROLL for (int r = 0; r < R; ++r) {
      const P xr = pset1<P>(x[r * xs + k]);
      MTK_UNROLL for (int v = 0; v < V; ++v) a[r][v] = pmadd(xr, wk[v], a[r][v]);
    }
  };
  Index k = 0;
  for (; k + U <= inner; k += U) MTK_UNROLL for (int u = 0; u < U; ++u) step(acc[u], k + u);
  for (; k < inner; ++k) step(acc[0], k);
  MTK_UNROLL for (int u = 1; u < U; ++u) MTK_UNROLL for (int r = 0; r < R; ++r) MTK_UNROLL for (int v = 0; v < V; ++v) acc[0][r][v] =
      padd(acc[0][r][v], acc[u][r][v]);
  MTK_UNROLL for (int r = 0; r < R; ++r) MTK_UNROLL for (int v = 0; v < V; ++v) pstoreu(y + r * ys + v * n, acc[0][r][v]);
}

// Rows [0, rows) (a multiple of R) of y's columns [c, c + V*n), in blocks of R rows.
template <int R, int V, bool Add, class P, class S>
inline void column_panel(const S* x, Index xs, const S* w, Index ws, S* y, Index ys, Index rows, Index inner, Index c) {
  for (Index r = 0; r < rows; r += R) block<R, V, Add, P>(x + r * xs, xs, w + c, ws, y + r * ys + c, ys, inner);
}

// Columns [c, cols): panels V packets wide, then narrower ones, then the same with half
// packets (the paper's 8-wide latent on 16-wide registers), then the last few columns.
template <int R, int V, bool Add, class P, class S>
void columns_from(const S* x, Index xs, const S* w, Index ws, S* y, Index ys, Index rows, Index inner, Index c, Index cols) {
  using Half = typename Eigen::internal::unpacket_traits<P>::half;
  constexpr int n = Eigen::internal::unpacket_traits<P>::size;
  if constexpr (n > 1)
    for (; c + V * n <= cols; c += V * n) column_panel<R, V, Add, P>(x, xs, w, ws, y, ys, rows, inner, c);
  if constexpr (V > 1) {
    columns_from<R, V / 2, Add, P>(x, xs, w, ws, y, ys, rows, inner, c, cols);
  } else if constexpr (Eigen::internal::unpacket_traits<Half>::size < n) {  // a narrower packet exists
    columns_from<R, 1, Add, Half>(x, xs, w, ws, y, ys, rows, inner, c, cols);
  } else if (c < cols && cols >= n) {
    // The last columns, fewer than the narrowest packet holds: that packet ending at the
    // last column, through scratch (it overlaps columns already written, left alone).
    const Index start = cols - n;
    S scratch[R * n];
    for (Index r = 0; r < rows; r += R) {
      block<R, 1, false, P>(x + r * xs, xs, w + start, ws, scratch, n, inner);
      for (int i = 0; i < R; ++i)
        for (Index j = c; j < cols; ++j) {
          S& out = y[(r + i) * ys + j];
          out = (Add ? out : S(0)) + scratch[i * n + (j - start)];
        }
    }
  } else {
    // Fewer columns than any packet holds. Four partial sums, so that one long chain of
    // dependent additions does not set the pace.
    for (Index r = 0; r < rows; ++r)
      for (Index j = c; j < cols; ++j) {
        S sum[4] = {Add ? y[r * ys + j] : S(0), S(0), S(0), S(0)};
        Index k = 0;
        for (; k + 4 <= inner; k += 4)
          for (int q = 0; q < 4; ++q) sum[q] += x[r * xs + k + q] * w[(k + q) * ws + j];
        for (; k < inner; ++k) sum[0] += x[r * xs + k] * w[k * ws + j];
        y[r * ys + j] = (sum[0] + sum[1]) + (sum[2] + sum[3]);
      }
  }
}

// Rows in blocks of 8, then 4, 2 and 1. Each block keeps 16 accumulators (8 for one row)
// so that enough independent multiply-adds are in flight: fewer rows, wider panels.
template <bool Add, class S>
void multiply(const S* x, Index xs, const S* w, Index ws, S* y, Index ys, Index rows, Index inner, Index cols) {
  using P = typename Eigen::internal::packet_traits<S>::type;
  const Index whole = rows / 8 * 8;
  if (whole) columns_from<8, 2, Add, P>(x, xs, w, ws, y, ys, whole, inner, 0, cols);
  Index r = whole;
  if (rows - r >= 4) columns_from<4, 4, Add, P>(x + r * xs, xs, w, ws, y + r * ys, ys, 4, inner, 0, cols), r += 4;
  if (rows - r >= 2) columns_from<2, 8, Add, P>(x + r * xs, xs, w, ws, y + r * ys, ys, 2, inner, 0, cols), r += 2;
  if (rows - r >= 1) columns_from<1, 8, Add, P>(x + r * xs, xs, w, ws, y + r * ys, ys, 1, inner, 0, cols);
}

template <class M>
constexpr bool is_row_major = static_cast<bool>(std::decay_t<M>::Flags& Eigen::RowMajorBit);

template <bool Add, class X, class W, class Y>
void product(const X& x, const W& w, Y& y) {
  static_assert(is_row_major<X> && is_row_major<W> && is_row_major<Y>, "row_product reads row-major operands");
  eigen_assert(x.cols() == w.rows() && y.rows() == x.rows() && y.cols() == w.cols());
  eigen_assert(x.innerStride() == 1 && w.innerStride() == 1 && y.innerStride() == 1);
  multiply<Add>(x.data(), x.outerStride(), w.data(), w.outerStride(), y.data(), y.outerStride(), x.rows(), x.cols(), w.cols());
}

#undef MTK_UNROLL
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace row_product_detail

// y = x w.   x [rows x inner], w [inner x cols], y [rows x cols], each row-major with
// contiguous rows (a matrix, a map, or a block of rows or columns of one). y must not
// overlap x or w.
template <class X, class W, class Y>
void row_product(const X& x, const W& w, Y&& y) {
  row_product_detail::product<false>(x, w, y);
}

// y += x w, the same shapes.
template <class X, class W, class Y>
void row_product_add(const X& x, const W& w, Y&& y) {
  row_product_detail::product<true>(x, w, y);
}

}  // namespace mtk::vrnn
