// Packed products for the evaluator networks (see packed_linear.hpp). A tile is up to 6 rows x 64
// columns held in 24 AVX-512 accumulators; depth is walked in blocks of 256 so the panel's slice
// stays in cache across the row tiles, with partial sums kept in memory between blocks (storing and
// reloading a float changes nothing, so each output is still one FMA chain in k order).
#include "evaluator/features/packed_linear.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace unihm {
namespace {

constexpr int P = PackedMatrix::kPanel;
constexpr int kRows = 6;
constexpr Eigen::Index kDepth = 256;

using TileFn = void (*)(const float*, Eigen::Index, const float*, Eigen::Index, Eigen::Index, float*);

// acc[r][c] = fma(x[r][k], panel[k][c], acc[r][c]) for k in [k0, k1): the plain C++ form of the chain.
template <int R>
void tile_generic(const float* x, Eigen::Index ldx, const float* panel, Eigen::Index k0, Eigen::Index k1,
                  float* acc) {
  for (Eigen::Index k = k0; k < k1; ++k) {
    const float* b = panel + k * P;
    for (int r = 0; r < R; ++r) {
      const float a = x[r * ldx + k];
      float* c = acc + r * P;
      for (int j = 0; j < P; ++j) c[j] = std::fma(a, b[j], c[j]);
    }
  }
}

// The same chain, sixteen columns per instruction.
template <int R>
__attribute__((target("avx512f"))) void tile_avx512(const float* x, Eigen::Index ldx, const float* panel,
                                                    Eigen::Index k0, Eigen::Index k1, float* acc) {
  __m512 c[R][4];
  for (int r = 0; r < R; ++r)
    for (int j = 0; j < 4; ++j) c[r][j] = _mm512_loadu_ps(acc + r * P + 16 * j);
  for (Eigen::Index k = k0; k < k1; ++k) {
    const float* b = panel + k * P;
    const __m512 b0 = _mm512_loadu_ps(b), b1 = _mm512_loadu_ps(b + 16), b2 = _mm512_loadu_ps(b + 32),
                 b3 = _mm512_loadu_ps(b + 48);
    for (int r = 0; r < R; ++r) {
      const __m512 a = _mm512_set1_ps(x[r * ldx + k]);
      c[r][0] = _mm512_fmadd_ps(a, b0, c[r][0]);
      c[r][1] = _mm512_fmadd_ps(a, b1, c[r][1]);
      c[r][2] = _mm512_fmadd_ps(a, b2, c[r][2]);
      c[r][3] = _mm512_fmadd_ps(a, b3, c[r][3]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int j = 0; j < 4; ++j) _mm512_storeu_ps(acc + r * P + 16 * j, c[r][j]);
}

bool use_avx512() {
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
}

TileFn tile_for(int rows) {
  static const TileFn avx[kRows] = {tile_avx512<1>, tile_avx512<2>, tile_avx512<3>,
                                    tile_avx512<4>, tile_avx512<5>, tile_avx512<6>};
  static const TileFn plain[kRows] = {tile_generic<1>, tile_generic<2>, tile_generic<3>,
                                      tile_generic<4>, tile_generic<5>, tile_generic<6>};
  return (use_avx512() ? avx : plain)[rows - 1];
}

}  // namespace

PackedMatrix pack_weights(const RowMatrixF& w) {
  PackedMatrix m;
  m.in = w.cols();
  m.out = w.rows();
  m.data.assign(static_cast<std::size_t>(m.panels() * m.in * P), 0.0f);
  for (Eigen::Index o = 0; o < m.out; ++o) {
    float* dst = m.data.data() + (o / P) * m.in * P + o % P;
    for (Eigen::Index k = 0; k < m.in; ++k) dst[k * P] = w(o, k);
  }
  return m;
}

void packed_product(const float* x, Eigen::Index rows, Eigen::Index ldx, const PackedMatrix& w, Eigen::Index p0,
                    Eigen::Index p1, const float* bias, bool leaky, float slope, float* y, Eigen::Index ldy) {
  if (rows <= 0) return;
  // Per-thread scratch that only grows: a fresh (rows x 64) buffer per call would be new pages,
  // and a page fault costs microseconds on a virtual machine.
  thread_local std::vector<float> acc;
  const auto acc_size = static_cast<std::size_t>(rows * P);
  if (acc.size() < acc_size) acc.resize(acc_size);
  for (Eigen::Index p = p0; p < p1; ++p) {
    const float* panel = w.panel(p);
    std::fill(acc.begin(), acc.begin() + static_cast<std::ptrdiff_t>(acc_size), 0.0f);
    for (Eigen::Index k0 = 0; k0 < w.in; k0 += kDepth) {
      const Eigen::Index k1 = std::min(w.in, k0 + kDepth);
      for (Eigen::Index r0 = 0; r0 < rows; r0 += kRows) {
        const int r = static_cast<int>(std::min<Eigen::Index>(kRows, rows - r0));
        tile_for(r)(x + r0 * ldx, ldx, panel, k0, k1, acc.data() + r0 * P);
      }
    }
    const Eigen::Index c0 = p * P, cols = std::min<Eigen::Index>(P, w.out - c0);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const float* a = acc.data() + r * P;
      float* out = y + r * ldy + c0;
      for (Eigen::Index j = 0; j < cols; ++j) {
        const float v = bias ? a[j] + bias[c0 + j] : a[j];
        out[j] = leaky ? (v > 0.0f ? v : slope * v) : v;
      }
    }
  }
}

}  // namespace unihm
