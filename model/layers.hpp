#pragma once
// The building blocks every UniHM network uses, as plain structs of weights with forward functions
// (PyTorch semantics and weight layouts, so state-dict tensors load as they are):
//   Linear (y = x W^T + b), LayerNorm, Conv1d (time-major), activations, row softmax, multi-head
//   attention (self / causal / cross, with a KV cache for token-by-token decoding).
// Activations are time-major row-major matrices: row = token / frame / point, column = channel.
//
// Deterministic: products are split in FIXED column blocks (never by thread count), so a result is
// bit-identical whatever the OpenMP thread count. Eigen itself runs single-threaded.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <cmath>

namespace unihm {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

namespace nn {

// How a file stored a weight: float32, or the raw bits of IEEE half / bfloat16.
enum class HalfFormat { none, f16, bf16 };

struct Linear {
  RowMatrixF weight;      // (out, in), as nn.Linear stores it
  Eigen::RowVectorXf bias;  // (out) or empty (no bias)
  // When the file stored the weight in 16 bits: those bits, (out, in) row-major. Products over few
  // rows read them (half the bytes of `weight`, converted exactly, so the same values). They must
  // mirror `weight`: code that changes `weight` after loading clears them.
  std::vector<std::uint16_t> weight_half;
  HalfFormat half_format = HalfFormat::none;
  int in() const { return static_cast<int>(weight.cols()); }
  int out() const { return static_cast<int>(weight.rows()); }
  // y (rows, out) = x (rows, in) W^T + b.
  RowMatrixF operator()(const Eigen::Ref<const RowMatrixF>& x) const;
  void forward(const Eigen::Ref<const RowMatrixF>& x, RowMatrixF& y) const;
};

struct LayerNorm {
  Eigen::RowVectorXf weight, bias;  // (dim)
  float eps = 1e-5f;
  void apply(RowMatrixF& x) const;  // in place, per row (biased variance, as PyTorch)
};

// nn.Conv1d over time-major input x (T, in) -> (T_out, out). weight (out, in, k) is re-laid at load
// as (out, k * in) with column j * in + c = W[o, c, j], so one GEMM over im2col rows does it.
struct Conv1d {
  RowMatrixF weight;        // (out, k * in)
  Eigen::RowVectorXf bias;  // (out) or empty
  int in = 0, out = 0, kernel = 1, stride = 1, padding = 0;
  RowMatrixF operator()(const Eigen::Ref<const RowMatrixF>& x) const;
  // From a PyTorch (out, in, k) C-order buffer.
  static Conv1d from_torch(const float* w, int out, int in, int kernel, const float* bias, int stride,
                           int padding);
};

void gelu(RowMatrixF& x);        // exact (erf) GELU, nn.GELU()
void gelu_tanh(RowMatrixF& x);   // nn.GELU(approximate="tanh")
void quick_gelu(RowMatrixF& x);  // x * sigmoid(1.702 x), OpenAI CLIP
void silu(RowMatrixF& x);
inline float silu(float v) { return v / (1.0f + std::exp(-v)); }  // one value, the same bits
void relu(RowMatrixF& x);
void softmax_rows(Eigen::Ref<RowMatrixF> x);  // numerically stable, per row

// Keys and values of one attention layer seen so far (token-by-token decoding).
struct KVCache {
  RowMatrixF k, v;  // (capacity, width); rows [0, length) are filled
  int length = 0;
  void reset(int capacity, int width);
};

// nn.MultiheadAttention semantics (batch_first, in_proj packed as [q; k; v] (3W, W), out_proj).
struct MultiHeadAttention {
  Linear in_proj;   // (3W, W)
  Linear out_proj;  // (W, W)
  int heads = 1;
  int width() const { return out_proj.out(); }
  // Self-attention over x (L, W); causal: token i sees 0..i.
  RowMatrixF self_attention(const Eigen::Ref<const RowMatrixF>& x, bool causal) const;
  // Causal self-attention of new rows x (n, W) appended after the cache's rows; updates the cache.
  RowMatrixF self_attention_cached(const Eigen::Ref<const RowMatrixF>& x, KVCache& cache) const;
  // Cross-attention: queries from x (L, W), keys/values from memory (M, W), no mask.
  RowMatrixF cross_attention(const Eigen::Ref<const RowMatrixF>& x, const Eigen::Ref<const RowMatrixF>& memory) const;
};

// softmax(q k^T / sqrt(d) [+ causal offset mask]) v for one head's slices; q (Lq, d), k/v (Lk, d).
// causal_offset >= 0: query i sees keys 0..causal_offset + i; < 0: no mask.
RowMatrixF scaled_dot_attention(const Eigen::Ref<const RowMatrixF>& q, const Eigen::Ref<const RowMatrixF>& k,
                                const Eigen::Ref<const RowMatrixF>& v, int causal_offset);

}  // namespace nn
}  // namespace unihm
