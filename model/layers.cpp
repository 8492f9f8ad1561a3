// The UniHM building blocks (see layers.hpp). Fixed column blocks make results thread-independent.
#include "model/layers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace unihm::nn {

namespace {
constexpr Eigen::Index kColumnBlock = 64;  // output columns per parallel task; never thread-dependent
// Below this many multiply-adds a product runs on the calling thread (no fork/join overhead).
constexpr double kParallelWork = 2.0e5;

// y(:, block) = x W(block, :)^T + b(block), over fixed column blocks.
void blocked_product(const Eigen::Ref<const RowMatrixF>& x, const RowMatrixF& w, const Eigen::RowVectorXf& b,
                     RowMatrixF& y) {
  const Eigen::Index rows = x.rows(), out = w.rows();
  y.resize(rows, out);
  if (rows == 0 || out == 0) return;
  const int blocks = static_cast<int>((out + kColumnBlock - 1) / kColumnBlock);
  const bool parallel = static_cast<double>(rows) * out * w.cols() >= kParallelWork;
#pragma omp parallel for schedule(static) if (parallel)
  for (int blk = 0; blk < blocks; ++blk) {
    const Eigen::Index c0 = static_cast<Eigen::Index>(blk) * kColumnBlock;
    const Eigen::Index n = std::min<Eigen::Index>(kColumnBlock, out - c0);
    y.middleCols(c0, n).noalias() = x * w.middleRows(c0, n).transpose();
    if (b.size() > 0) y.middleCols(c0, n).rowwise() += b.segment(c0, n);
  }
}
}  // namespace

void Linear::forward(const Eigen::Ref<const RowMatrixF>& x, RowMatrixF& y) const {
  if (x.cols() != weight.cols())
    throw std::invalid_argument("Linear: input has " + std::to_string(x.cols()) + " columns, expected " +
                                std::to_string(weight.cols()));
  blocked_product(x, weight, bias, y);
}

RowMatrixF Linear::operator()(const Eigen::Ref<const RowMatrixF>& x) const {
  RowMatrixF y;
  forward(x, y);
  return y;
}

void LayerNorm::apply(RowMatrixF& x) const {
  const Eigen::Index d = x.cols();
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    auto row = x.row(r);
    const float mean = row.sum() / static_cast<float>(d);
    row.array() -= mean;
    const float var = row.squaredNorm() / static_cast<float>(d);
    row *= 1.0f / std::sqrt(var + eps);
    row = row.cwiseProduct(weight) + bias;
  }
}

Conv1d Conv1d::from_torch(const float* w, int out, int in, int kernel, const float* bias, int stride,
                          int padding) {
  Conv1d c;
  c.in = in, c.out = out, c.kernel = kernel, c.stride = stride, c.padding = padding;
  c.weight.resize(out, static_cast<Eigen::Index>(kernel) * in);
  for (int o = 0; o < out; ++o)
    for (int ch = 0; ch < in; ++ch)
      for (int j = 0; j < kernel; ++j)
        c.weight(o, static_cast<Eigen::Index>(j) * in + ch) = w[(static_cast<std::size_t>(o) * in + ch) * kernel + j];
  if (bias) c.bias = Eigen::Map<const Eigen::RowVectorXf>(bias, out);
  return c;
}

RowMatrixF Conv1d::operator()(const Eigen::Ref<const RowMatrixF>& x) const {
  if (x.cols() != in)
    throw std::invalid_argument("Conv1d: input has " + std::to_string(x.cols()) + " channels, expected " +
                                std::to_string(in));
  const Eigen::Index t_in = x.rows();
  const Eigen::Index t_out = (t_in + 2 * padding - kernel) / stride + 1;
  if (t_out <= 0) throw std::invalid_argument("Conv1d: input of " + std::to_string(t_in) + " frames is too short");
  RowMatrixF cols = RowMatrixF::Zero(t_out, static_cast<Eigen::Index>(kernel) * in);  // im2col
  for (Eigen::Index t = 0; t < t_out; ++t)
    for (int j = 0; j < kernel; ++j) {
      const Eigen::Index src = t * stride - padding + j;
      if (src >= 0 && src < t_in) cols.row(t).segment(static_cast<Eigen::Index>(j) * in, in) = x.row(src);
    }
  RowMatrixF y;
  blocked_product(cols, weight, bias, y);
  return y;
}

void gelu(RowMatrixF& x) {
  x = x.unaryExpr([](float v) { return 0.5f * v * (1.0f + std::erf(v * 0.70710678118654752f)); });
}
void gelu_tanh(RowMatrixF& x) {
  x = x.unaryExpr([](float v) {
    return 0.5f * v * (1.0f + std::tanh(0.79788456080286536f * (v + 0.044715f * v * v * v)));
  });
}
void quick_gelu(RowMatrixF& x) {
  x = x.unaryExpr([](float v) { return v / (1.0f + std::exp(-1.702f * v)); });
}
void silu(RowMatrixF& x) {
  x = x.unaryExpr([](float v) { return silu(v); });
}
void relu(RowMatrixF& x) { x = x.cwiseMax(0.0f); }

void softmax_rows(Eigen::Ref<RowMatrixF> x) {
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    auto row = x.row(r);
    const float m = row.maxCoeff();
    if (!std::isfinite(m)) continue;  // an all-masked row stays as it is (never happens causally)
    row = (row.array() - m).exp();
    row /= row.sum();
  }
}

void KVCache::reset(int capacity, int width) {
  k.resize(capacity, width);
  v.resize(capacity, width);
  length = 0;
}

RowMatrixF scaled_dot_attention(const Eigen::Ref<const RowMatrixF>& q, const Eigen::Ref<const RowMatrixF>& k,
                                const Eigen::Ref<const RowMatrixF>& v, int causal_offset) {
  const float scale = 1.0f / std::sqrt(static_cast<float>(q.cols()));
  RowMatrixF scores = (q * scale) * k.transpose();
  if (causal_offset >= 0)
    for (Eigen::Index i = 0; i < scores.rows(); ++i)
      for (Eigen::Index j = causal_offset + i + 1; j < scores.cols(); ++j)
        scores(i, j) = -std::numeric_limits<float>::infinity();
  softmax_rows(scores);
  return scores * v;
}

namespace {
// Concatenated per-head attention outputs, then the output projection.
RowMatrixF attend(const MultiHeadAttention& a, const Eigen::Ref<const RowMatrixF>& q,
                  const Eigen::Ref<const RowMatrixF>& k, const Eigen::Ref<const RowMatrixF>& v, int causal_offset) {
  const int w = a.width(), d = w / a.heads;
  RowMatrixF heads_out(q.rows(), w);
  for (int h = 0; h < a.heads; ++h)
    heads_out.middleCols(h * d, d) =
        scaled_dot_attention(q.middleCols(h * d, d), k.middleCols(h * d, d), v.middleCols(h * d, d), causal_offset);
  return a.out_proj(heads_out);
}
}  // namespace

RowMatrixF MultiHeadAttention::self_attention(const Eigen::Ref<const RowMatrixF>& x, bool causal) const {
  const RowMatrixF qkv = in_proj(x);
  const int w = width();
  return attend(*this, qkv.leftCols(w), qkv.middleCols(w, w), qkv.rightCols(w), causal ? 0 : -1);
}

RowMatrixF MultiHeadAttention::self_attention_cached(const Eigen::Ref<const RowMatrixF>& x, KVCache& cache) const {
  const RowMatrixF qkv = in_proj(x);
  const int w = width(), n = static_cast<int>(x.rows()), past = cache.length;
  if (past + n > cache.k.rows())
    throw std::invalid_argument("KVCache: capacity " + std::to_string(cache.k.rows()) + " exceeded");
  cache.k.middleRows(past, n) = qkv.middleCols(w, w);
  cache.v.middleRows(past, n) = qkv.rightCols(w);
  cache.length = past + n;
  return attend(*this, qkv.leftCols(w), cache.k.topRows(cache.length), cache.v.topRows(cache.length), past);
}

RowMatrixF MultiHeadAttention::cross_attention(const Eigen::Ref<const RowMatrixF>& x,
                                               const Eigen::Ref<const RowMatrixF>& memory) const {
  const int w = width();
  // in_proj rows [0, W) project queries, [W, 3W) keys and values: products over those row blocks,
  // no copy of the weights.
  RowMatrixF q = x * in_proj.weight.topRows(w).transpose();
  RowMatrixF kv = memory * in_proj.weight.bottomRows(2 * w).transpose();
  if (in_proj.bias.size() > 0) {
    q.rowwise() += in_proj.bias.head(w);
    kv.rowwise() += in_proj.bias.tail(2 * w);
  }
  return attend(*this, q, kv.leftCols(w), kv.rightCols(w), -1);
}

}  // namespace unihm::nn
