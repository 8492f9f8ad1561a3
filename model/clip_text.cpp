// CLIP's text tower over packed captions (see clip_text.hpp).
#include "model/clip_text.hpp"

#include <algorithm>
#include <stdexcept>

#include "model/weight_reader.hpp"

namespace unihm {

namespace {
// Number of "prefix transformer.resblocks.{i}.ln_1.weight" present from 0 on.
int count_blocks(const WeightReader& w) {
  int n = 0;
  while (w.has("transformer.resblocks." + std::to_string(n) + ".ln_1.weight")) ++n;
  return n;
}

// Position of the first maximal id (torch.argmax): CLIP's end-of-text token.
int pooled_position(const std::vector<int>& ids) {
  return static_cast<int>(std::max_element(ids.begin(), ids.end()) - ids.begin());
}
}  // namespace

ClipTextModel ClipTextModel::load(const SafetensorsFile& file, const std::string& prefix) {
  const WeightReader w(file, prefix);
  ClipTextModel m;
  m.token_embedding_ = w.matrix("token_embedding.weight", -1, -1);
  ClipTextConfig& c = m.config_;
  c.vocab = static_cast<int>(m.token_embedding_.rows());
  c.width = static_cast<int>(m.token_embedding_.cols());
  m.positional_ = w.matrix("positional_embedding", -1, c.width);
  c.context = static_cast<int>(m.positional_.rows());
  c.layers = w.meta_int("text.layers", count_blocks(w));
  c.heads = w.meta_int("text.heads", std::max(1, c.width / 64));
  for (int i = 0; i < c.layers; ++i) {
    const WeightReader r = w.child("transformer.resblocks." + std::to_string(i));
    Block b;
    b.ln_1 = r.layer_norm("ln_1", c.width);
    b.attn = r.attention("attn", c.width, c.heads);
    b.ln_2 = r.layer_norm("ln_2", c.width);
    b.c_fc = r.linear("mlp.c_fc", c.width, -1);
    b.c_proj = r.linear("mlp.c_proj", b.c_fc.out(), c.width);
    m.blocks_.push_back(std::move(b));
  }
  m.ln_final_ = w.layer_norm("ln_final", c.width);
  m.projection_ = w.matrix("text_projection", c.width, -1);
  c.embed_dim = static_cast<int>(m.projection_.cols());
  return m;
}

// x += attn(ln_1(x)) with a causal mask inside each caption; x += c_proj(quick_gelu(c_fc(ln_2(x)))).
// starts: first row of each caption in x, plus x.rows() at the end.
void ClipTextModel::run_block(const Block& b, RowMatrixF& x, const std::vector<int>& starts) const {
  RowMatrixF h = x;
  b.ln_1.apply(h);
  const RowMatrixF qkv = b.attn.in_proj(h);
  const int w = config_.width, heads = config_.heads, d = w / heads;
  const int captions = static_cast<int>(starts.size()) - 1;
  RowMatrixF mixed(x.rows(), w);
#pragma omp parallel for schedule(dynamic)
  for (int task = 0; task < captions * heads; ++task) {
    const int c = task / heads, hd = task % heads, r0 = starts[c], n = starts[c + 1] - r0;
    mixed.block(r0, hd * d, n, d) = nn::scaled_dot_attention(qkv.block(r0, hd * d, n, d),
                                                             qkv.block(r0, w + hd * d, n, d),
                                                             qkv.block(r0, 2 * w + hd * d, n, d), 0);
  }
  x += b.attn.out_proj(mixed);
  h = x;
  b.ln_2.apply(h);
  RowMatrixF f = b.c_fc(h);
  nn::quick_gelu(f);
  x += b.c_proj(f);
}

RowMatrixF ClipTextModel::encode_ids(const std::vector<std::vector<int>>& captions, bool full_context) const {
  std::vector<int> starts{0}, pooled;
  for (const auto& ids : captions) {
    if (ids.empty() || static_cast<int>(ids.size()) > config_.context)
      throw std::invalid_argument("CLIP text: a caption has " + std::to_string(ids.size()) + " tokens, expected 1.." +
                                  std::to_string(config_.context));
    for (int id : ids)
      if (id < 0 || id >= config_.vocab)
        throw std::invalid_argument("CLIP text: token id " + std::to_string(id) + " outside the vocabulary of " +
                                    std::to_string(config_.vocab));
    const int p = pooled_position(ids);
    pooled.push_back(starts.back() + p);
    starts.push_back(starts.back() + (full_context ? static_cast<int>(ids.size()) : p + 1));
  }
  RowMatrixF x(starts.back(), config_.width);
  for (std::size_t c = 0; c < captions.size(); ++c)
    for (int t = 0; t < starts[c + 1] - starts[c]; ++t)
      x.row(starts[c] + t) = token_embedding_.row(captions[c][t]) + positional_.row(t);
  for (const Block& b : blocks_) run_block(b, x, starts);
  RowMatrixF feats(static_cast<Eigen::Index>(captions.size()), config_.width);
  for (std::size_t c = 0; c < captions.size(); ++c) feats.row(c) = x.row(pooled[c]);
  ln_final_.apply(feats);
  return feats * projection_;
}

ClipTextEncoder::ClipTextEncoder(ClipTextModel model, BpeTokenizer tokenizer)
    : model_(std::move(model)), tokenizer_(std::move(tokenizer)) {
  if (tokenizer_.vocab_size() > model_.config().vocab)
    throw std::invalid_argument("CLIP text: the BPE file '" + tokenizer_.path() + "' gives " +
                                std::to_string(tokenizer_.vocab_size()) + " tokens, the model's vocabulary has " +
                                std::to_string(model_.config().vocab));
}

ClipTextEncoder::ClipTextEncoder(const SafetensorsFile& file, const std::string& bpe_path)
    : ClipTextEncoder(ClipTextModel::load(file), BpeTokenizer(bpe_path)) {}

Eigen::RowVectorXf ClipTextEncoder::encode(const std::string& text) const {
  return model_.encode_ids({tokenizer_.tokenize(text, model_.config().context)}).row(0);
}

RowMatrixF ClipTextEncoder::encode_batch(const std::vector<std::string>& texts) const {
  RowMatrixF out(static_cast<Eigen::Index>(texts.size()), dim());
  for (std::size_t first = 0; first < texts.size(); first += kBatch) {
    const std::size_t n = std::min<std::size_t>(kBatch, texts.size() - first);
    std::vector<std::vector<int>> ids;
    for (std::size_t i = 0; i < n; ++i) ids.push_back(tokenizer_.tokenize(texts[first + i], model_.config().context));
    out.middleRows(first, n) = model_.encode_ids(ids);
  }
  return out;
}

}  // namespace unihm
