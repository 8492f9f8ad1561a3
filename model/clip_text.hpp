#pragma once
// CLIP's text tower (OpenAI ViT-B/32: 12 pre-LN residual blocks, width 512, 8 heads, context 77, vocab
// 49408, QuickGELU MLP, causal mask, ln_final, the feature at the end-of-text token (the argmax id,
// first occurrence, as CLIP pools), times text_projection (width, embed_dim): x @ P, not P^T).
//
// Weights: OpenAI's state-dict names under "text." (token_embedding.weight, positional_embedding,
// transformer.resblocks.{i}.{ln_1, attn.in_proj_weight, attn.in_proj_bias, attn.out_proj, ln_2,
// mlp.c_fc, mlp.c_proj}, ln_final, text_projection). Sizes come from the tensor shapes; layers from
// metadata "text.layers" (else the resblocks present), heads from "text.heads" (else width / 64, as
// CLIP builds it). F32 / F16 / BF16 tensors load.
//
// Work past the end-of-text token is skipped: with the causal mask no position <= EOT attends to a
// later one, so rows 0..EOT are exactly what the full-context pass computes there (the test compares
// both). Captions of a batch are packed row-wise so every weight matrix is read once per batch.
// Deterministic whatever the OpenMP thread count (layers.hpp's fixed blocks; per-caption attention).
// A caption's features may differ in the last bits between batches of different sizes (the products
// see another row count); encode_batch always packs the same fixed groups of kBatch captions.
#include <string>
#include <vector>

#include "model/bpe_tokenizer.hpp"
#include "model/layers.hpp"
#include "model/safetensors.hpp"
#include "model/text_encoder.hpp"

namespace unihm {

struct ClipTextConfig {
  int layers = 0, width = 0, heads = 0, context = 0, vocab = 0, embed_dim = 0;
};

class ClipTextModel {
 public:
  // WeightFileError naming the file and tensor when one is missing or mis-shaped.
  static ClipTextModel load(const SafetensorsFile& file, const std::string& prefix = "text.");
  const ClipTextConfig& config() const { return config_; }

  // captions[i]: token ids (at most `context`, e.g. BpeTokenizer::tokenize), pooled at their argmax.
  // full_context: also compute the positions past EOT (for tests; the result is the same).
  // std::invalid_argument on an empty / too long sequence or an id outside the vocabulary.
  RowMatrixF encode_ids(const std::vector<std::vector<int>>& captions, bool full_context = false) const;

 private:
  struct Block {
    nn::LayerNorm ln_1, ln_2;
    nn::MultiHeadAttention attn;
    nn::Linear c_fc, c_proj;
  };
  void run_block(const Block& b, RowMatrixF& x, const std::vector<int>& starts) const;

  ClipTextConfig config_;
  RowMatrixF token_embedding_;  // (vocab, width)
  RowMatrixF positional_;       // (context, width)
  std::vector<Block> blocks_;
  nn::LayerNorm ln_final_;
  RowMatrixF projection_;  // (width, embed_dim)
};

// BPE tokenizer + tower: TextEncoder "clip".
class ClipTextEncoder : public TextEncoder {
 public:
  static constexpr int kBatch = 32;  // captions packed per forward (fixed: results never depend on threads)
  // std::invalid_argument when the tokenizer's vocabulary does not fit the model's.
  ClipTextEncoder(ClipTextModel model, BpeTokenizer tokenizer);
  ClipTextEncoder(const SafetensorsFile& file, const std::string& bpe_path);

  int dim() const override { return model_.config().embed_dim; }
  Eigen::RowVectorXf encode(const std::string& text) const override;
  RowMatrixF encode_batch(const std::vector<std::string>& texts) const override;
  const ClipTextModel& model() const { return model_; }
  const BpeTokenizer& tokenizer() const { return tokenizer_; }

 private:
  ClipTextModel model_;
  BpeTokenizer tokenizer_;
};

}  // namespace unihm
