// Matrix-vector products per row for few-row Linear layers (see few_rows_linear.hpp).
// GCC 12's AVX-512 intrinsic headers raise -Wmaybe-uninitialized false positives from their own
// _mm*_undefined placeholders; the pragma must precede the first include of immintrin.h (via Eigen).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "model/few_rows_linear.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace unihm {

namespace {
constexpr Eigen::Index kMaxRows = 4;
constexpr Eigen::Index kBlock = 64;        // output columns per task, never thread-dependent
// Multiply-adds below which one thread does it all. On an idle machine a fork/join costs a few
// microseconds, so even the denoiser's 2 x 512 x 512 products gain from 2 threads (0.33 -> 0.17 s
// per sample, measured); on an oversubscribed machine spinning barriers make any split slow.
constexpr double kParallelWork = 2.0e5;

// Columns [c0, c0 + n) of y = x W^T from float32 weights (Eigen's matrix-vector product per row).
void float_block(const nn::Linear& l, const Eigen::Ref<const RowMatrixF>& x, Eigen::Index c0, Eigen::Index n,
                 RowMatrixF& y) {
  const auto w = l.weight.middleRows(c0, n);
  for (Eigen::Index r = 0; r < x.rows(); ++r) y.row(r).segment(c0, n).noalias() = (w * x.row(r).transpose()).transpose();
}

#if defined(__AVX512F__)
// 16 weights from their 16-bit bits, exactly (half -> float and bfloat16 -> float lose nothing).
template <nn::HalfFormat F>
__m512 load16(const std::uint16_t* p, __mmask16 mask) {
  const __m256i bits = _mm256_maskz_loadu_epi16(mask, p);
  if constexpr (F == nn::HalfFormat::f16) return _mm512_cvtph_ps(bits);
  return _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_cvtepu16_epi32(bits), 16));
}

// Columns [c0, c0 + n) of y = x W^T from the 16-bit weights, 4 columns at a time (8 independent
// accumulators for 2 rows); per column a fixed summation order, so results never depend on threads.
template <nn::HalfFormat F>
void half_block(const nn::Linear& l, const Eigen::Ref<const RowMatrixF>& x, Eigen::Index c0, Eigen::Index n,
                RowMatrixF& y) {
  const Eigen::Index k = l.weight.cols(), rows = x.rows(), tail = k % 16;
  const __mmask16 tail_mask = static_cast<__mmask16>((1u << tail) - 1u);
  Eigen::Index c = c0;
  for (; c < c0 + n; c += 4) {
    const int cols = static_cast<int>(std::min<Eigen::Index>(4, c0 + n - c));
    __m512 acc[4][kMaxRows];
    for (auto& col : acc)
      for (auto& a : col) a = _mm512_setzero_ps();
    for (Eigen::Index j = 0; j < k; j += 16) {
      const __mmask16 mask = j + 16 <= k ? static_cast<__mmask16>(0xFFFF) : tail_mask;
      __m512 xv[kMaxRows];
      for (Eigen::Index r = 0; r < rows; ++r) xv[r] = _mm512_maskz_loadu_ps(mask, x.data() + r * x.outerStride() + j);
      for (int q = 0; q < cols; ++q) {
        const __m512 wv = load16<F>(l.weight_half.data() + (c + q) * k + j, mask);
        for (Eigen::Index r = 0; r < rows; ++r) acc[q][r] = _mm512_fmadd_ps(wv, xv[r], acc[q][r]);
      }
    }
    for (int q = 0; q < cols; ++q)
      for (Eigen::Index r = 0; r < rows; ++r) y(r, c + q) = _mm512_reduce_add_ps(acc[q][r]);  // a fixed shuffle tree
  }
}
#endif

void product_block(const nn::Linear& l, const Eigen::Ref<const RowMatrixF>& x, Eigen::Index c0, Eigen::Index n,
                   RowMatrixF& y) {
#if defined(__AVX512F__)
  if (l.half_format == nn::HalfFormat::f16) return half_block<nn::HalfFormat::f16>(l, x, c0, n, y);
  if (l.half_format == nn::HalfFormat::bf16) return half_block<nn::HalfFormat::bf16>(l, x, c0, n, y);
#endif
  float_block(l, x, c0, n, y);  // float32 files, or a build without AVX-512 (the same values)
}
}  // namespace

void few_rows_forward(const nn::Linear& l, const Eigen::Ref<const RowMatrixF>& x, RowMatrixF& y) {
  if (x.rows() > kMaxRows) {
    l.forward(x, y);
    return;
  }
  if (x.cols() != l.weight.cols())
    throw std::invalid_argument("Linear: input has " + std::to_string(x.cols()) + " columns, expected " +
                                std::to_string(l.weight.cols()));
  const Eigen::Index rows = x.rows(), out = l.weight.rows();
  y.resize(rows, out);
  const int blocks = static_cast<int>((out + kBlock - 1) / kBlock);
  const bool parallel = static_cast<double>(rows) * out * l.weight.cols() >= kParallelWork;
#pragma omp parallel for schedule(static) if (parallel)
  for (int b = 0; b < blocks; ++b) {
    const Eigen::Index c0 = static_cast<Eigen::Index>(b) * kBlock, n = std::min(kBlock, out - c0);
    product_block(l, x, c0, n, y);
    if (l.bias.size() > 0)
      for (Eigen::Index r = 0; r < rows; ++r) y.row(r).segment(c0, n) += l.bias.segment(c0, n);
  }
}

}  // namespace unihm
