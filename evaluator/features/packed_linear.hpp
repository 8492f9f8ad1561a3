#pragma once
// y = x W^T (+ b) for the evaluator networks, with W packed once in the order the kernel streams it
// (panels of 64 output columns, k-major), and bits that never depend on the batch: every output is
// one fused multiply-add chain over k = 0 .. K-1 in order, whatever the number of rows, the row's
// position in the batch, the kernel variant (AVX-512 or plain C++, chosen at run time) or the thread
// count. Eigen's products change their last bits with the row count, which would make an embedding
// depend on its batch-mates; this is what lets many motions share one product.
#include <cstdint>
#include <vector>

#include "metrics/matrix_types.hpp"

namespace unihm {

struct PackedMatrix {
  static constexpr int kPanel = 64;  // output columns per panel (four 16-float vectors)
  Eigen::Index in = 0, out = 0;
  std::vector<float> data;  // panel p, row k: columns p*64 .. p*64+63 of W^T (zero past `out`)
  Eigen::Index panels() const { return (out + kPanel - 1) / kPanel; }
  const float* panel(Eigen::Index p) const { return data.data() + p * in * kPanel; }
};

// Packs W (out, in), row-major as PyTorch stores nn.Linear weights.
PackedMatrix pack_weights(const RowMatrixF& w);

// y[r][c] = act(sum_k x[r][k] W[c][k] + bias[c]) for rows [0, rows) and columns [c0, c1) of the
// packed panels p0 .. (c0, c1 panel-aligned except c1 = out); single-threaded. x has row stride ldx,
// y row stride ldy. bias may be null (no bias); leaky applies LeakyReLU(slope) after the bias.
void packed_product(const float* x, Eigen::Index rows, Eigen::Index ldx, const PackedMatrix& w, Eigen::Index p0,
                    Eigen::Index p1, const float* bias, bool leaky, float slope, float* y, Eigen::Index ldy);

}  // namespace unihm
