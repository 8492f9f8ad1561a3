// The causal Transformer backbone with KV caches (see backbone.hpp).
#include "model/backbone.hpp"

#include "model/few_rows_linear.hpp"

#include <stdexcept>
#include <string>

namespace unihm {

namespace {
void need(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("Backbone: " + what);
}
}  // namespace

Backbone Backbone::load(const WeightReader& r, const BackboneConfig& dims) {
  Backbone b;
  BackboneConfig& c = b.config_;
  c = dims;
  c.layers = r.meta_int("backbone.layers", 9);
  c.heads = r.meta_int("backbone.heads", 16);
  c.width = r.meta_int("backbone.width", 512);
  c.ffn = r.meta_int("backbone.ffn", 2048);
  c.max_len = r.meta_int("backbone.max_len", 64);
  if (c.layers < 1 || c.width < 1 || c.ffn < 1 || c.max_len < 1 || c.heads < 1 || c.width % c.heads)
    throw WeightFileError(r.file().path(), "", "metadata backbone.* needs positive sizes and width divisible by heads");
  const int w = c.width;
  b.token_embedding_ = r.matrix("token_embedding.weight", c.codes + 1, w);
  b.pos_embedding_ = r.matrix("pos_embedding", c.max_len, w);
  b.null_text_ = r.vector("null_text", w);
  b.text_proj_ = r.linear("text_proj", c.text_dim, w);
  if (c.scene_dim > 0) b.scene_proj_ = r.linear("scene_proj", c.scene_dim, w);
  if (c.object_dim > 0) b.object_proj_ = r.linear("object_proj", c.object_dim, w);
  const nn::Linear traj = r.linear("traj_proj", c.dof, w);
  const nn::MultiHeadAttention fusion = r.attention("fusion", w, c.heads);
  b.fusion_q_.weight = fusion.in_proj.weight.topRows(w);
  b.fusion_q_.bias = fusion.in_proj.bias.head(w);
  // kv = W_kv (W_t x + b_t) + b_kv = (W_kv W_t) x + (W_kv b_t + b_kv)
  const RowMatrixF w_kv = fusion.in_proj.weight.bottomRows(2 * w);
  b.fusion_kv_.weight = w_kv * traj.weight;
  b.fusion_kv_.bias = traj.bias * w_kv.transpose() + fusion.in_proj.bias.tail(2 * w);
  b.fusion_out_ = fusion.out_proj;
  for (int i = 0; i < c.layers; ++i) {
    const WeightReader l = r.child("blocks." + std::to_string(i));
    b.blocks_.push_back({l.layer_norm("ln1", w), l.layer_norm("ln2", w), l.attention("attn", w, c.heads),
                         l.linear("fc1", w, c.ffn), l.linear("fc2", c.ffn, w)});
  }
  b.ln_final_ = r.layer_norm("ln_final", w);
  b.token_head_ = r.linear("token_head", w, c.codes);
  b.cme_head_ = r.linear("cme_head", w, w);
  return b;
}

BackboneState Backbone::start(int batch) const {
  BackboneState s;
  s.batch = batch;
  s.caches.assign(static_cast<std::size_t>(batch), std::vector<nn::KVCache>(static_cast<std::size_t>(config_.layers)));
  for (auto& row : s.caches)
    for (auto& cache : row) cache.reset(config_.max_len, config_.width);
  return s;
}

Eigen::RowVectorXf Backbone::text_token(const Eigen::Ref<const Eigen::RowVectorXf>& feature) const {
  need(feature.size() == config_.text_dim, "text feature of size " + std::to_string(feature.size()) +
                                               ", expected " + std::to_string(config_.text_dim));
  RowMatrixF out;
  few_rows_forward(text_proj_, feature, out);
  return out;
}

Eigen::RowVectorXf Backbone::scene_token(const Eigen::Ref<const Eigen::RowVectorXf>& latent) const {
  need(config_.scene_dim > 0, "this checkpoint has no scene condition");
  need(latent.size() == config_.scene_dim, "scene latent of size " + std::to_string(latent.size()));
  return scene_proj_(latent);
}

Eigen::RowVectorXf Backbone::object_token(const Eigen::Ref<const Eigen::RowVectorXf>& latent) const {
  need(config_.object_dim > 0, "this checkpoint has no object condition");
  need(latent.size() == config_.object_dim, "object latent of size " + std::to_string(latent.size()));
  return object_proj_(latent);
}

Eigen::RowVectorXf Backbone::token_embedding(std::int64_t token) const {
  need(token >= 0 && token <= config_.codes, "token " + std::to_string(token) + " outside [0, codes]");
  return token_embedding_.row(token);
}

Eigen::RowVectorXf Backbone::step_input(std::int64_t token, const Eigen::Ref<const RowMatrixF>& chunk) const {
  need(token >= 0 && token <= config_.codes, "token " + std::to_string(token) + " outside [0, codes]");
  need(chunk.rows() == config_.frames && chunk.cols() == config_.dof, "chunk must be (frames, dof)");
  const int w = config_.width, d = w / config_.heads;
  const RowMatrixF e = token_embedding_.row(token);
  RowMatrixF q, kv, fused;
  few_rows_forward(fusion_q_, e, q);
  fusion_kv_.forward(chunk, kv);
  RowMatrixF heads(1, w);
  for (int h = 0; h < config_.heads; ++h)
    heads.middleCols(h * d, d) = nn::scaled_dot_attention(q.middleCols(h * d, d), kv.middleCols(h * d, d),
                                                          kv.middleCols(w + h * d, d), -1);
  few_rows_forward(fusion_out_, heads, fused);
  return e + fused;
}

void Backbone::block_forward(const Block& blk, int layer, RowMatrixF& x, BackboneState& s) const {
  const int w = config_.width, d = w / config_.heads, n = static_cast<int>(x.rows()) / s.batch;
  const int past = s.length;
  RowMatrixF y = x, qkv, heads(x.rows(), w), t;
  blk.ln1.apply(y);
  few_rows_forward(blk.attn.in_proj, y, qkv);  // every batch row in one product
  for (int b = 0; b < s.batch; ++b) {
    nn::KVCache& cache = s.caches[static_cast<std::size_t>(b)][static_cast<std::size_t>(layer)];
    cache.k.middleRows(past, n) = qkv.block(b * n, w, n, w);
    cache.v.middleRows(past, n) = qkv.block(b * n, 2 * w, n, w);
    cache.length = past + n;
    for (int h = 0; h < config_.heads; ++h)
      heads.block(b * n, h * d, n, d) = nn::scaled_dot_attention(
          qkv.block(b * n, h * d, n, d), cache.k.block(0, h * d, past + n, d), cache.v.block(0, h * d, past + n, d), past);
  }
  few_rows_forward(blk.attn.out_proj, heads, t);
  x += t;
  y = x;
  blk.ln2.apply(y);
  few_rows_forward(blk.fc1, y, t);
  nn::gelu(t);
  few_rows_forward(blk.fc2, t, y);
  x += y;
}

void Backbone::forward(const Eigen::Ref<const RowMatrixF>& x_in, BackboneState& s, RowMatrixF& hidden) const {
  need(s.batch > 0 && x_in.rows() % s.batch == 0 && x_in.cols() == config_.width, "input rows do not split over the batch");
  const int n = static_cast<int>(x_in.rows()) / s.batch;
  need(s.length + n <= config_.max_len, "sequence of " + std::to_string(s.length + n) + " positions exceeds max_len " +
                                            std::to_string(config_.max_len));
  hidden = x_in;
  for (int b = 0; b < s.batch; ++b) hidden.middleRows(b * n, n) += pos_embedding_.middleRows(s.length, n);
  for (int l = 0; l < config_.layers; ++l) block_forward(blocks_[static_cast<std::size_t>(l)], l, hidden, s);
  s.length += n;
  ln_final_.apply(hidden);
}

void Backbone::token_logits(const Eigen::Ref<const RowMatrixF>& hidden, RowMatrixF& out) const {
  few_rows_forward(token_head_, hidden, out);
}

void Backbone::cme(const Eigen::Ref<const RowMatrixF>& hidden, RowMatrixF& out) const {
  few_rows_forward(cme_head_, hidden, out);
}

RowMatrixF Backbone::forward_full(const Eigen::Ref<const RowMatrixF>& x_in) const {
  need(x_in.rows() <= config_.max_len && x_in.cols() == config_.width, "input must be (<= max_len, width)");
  RowMatrixF x = x_in + pos_embedding_.topRows(x_in.rows()), y;
  for (const Block& blk : blocks_) {
    y = x;
    blk.ln1.apply(y);
    x += blk.attn.self_attention(y, true);
    y = x;
    blk.ln2.apply(y);
    RowMatrixF t = blk.fc1(y);
    nn::gelu(t);
    x += blk.fc2(t);
  }
  ln_final_.apply(x);
  return x;
}

}  // namespace unihm
