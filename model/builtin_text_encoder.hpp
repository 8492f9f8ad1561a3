#pragma once
// The built-in text encoder (no external files; the embedded benchmark's default): a word vocabulary
// stored in the weight file and a small bidirectional Transformer pooled at a leading <cls> token.
//   words : ASCII-lowercased caption split into maximal runs of [a-z0-9'] and non-ASCII bytes, at
//           most max_words of them; id 0 = <cls>, 1 = <unk>, 2 + i = vocabulary word i.
//   model : x = token_embedding[ids] + positional_embedding[0..n]; `layers` pre-LN blocks
//           x += attn(ln_1(x)) (no mask), x += fc2(GELU(fc1(ln_2(x)))); out = proj(ln_final(x[0])).
// Weights under "builtin_text.": token_embedding.weight (2 + words, D), positional_embedding
// (1 + max_words, D), layers.{i}.{ln_1, attn (nn.MultiheadAttention), ln_2, fc1, fc2}, ln_final, proj.
// Metadata: "builtin_text.vocab" (words joined by single spaces), "builtin_text.heads" (default 4),
// "builtin_text.layers" (default: the blocks present), "builtin_text.max_words" (default: positions - 1).
#include <string>
#include <unordered_map>
#include <vector>

#include "model/layers.hpp"
#include "model/safetensors.hpp"
#include "model/text_encoder.hpp"

namespace unihm {

class BuiltinTextEncoder : public TextEncoder {
 public:
  static constexpr int kCls = 0, kUnk = 1;
  // WeightFileError naming the file and tensor / metadata key on any problem.
  static BuiltinTextEncoder load(const SafetensorsFile& file);

  int dim() const override { return proj_.out(); }
  int width() const { return static_cast<int>(token_embedding_.cols()); }
  int max_words() const { return max_words_; }
  std::vector<int> tokenize(const std::string& text) const;  // <cls> + word ids
  std::vector<std::string> unknown_words(const std::string& text) const override;
  Eigen::RowVectorXf encode(const std::string& text) const override;

 private:
  std::vector<std::string> words(const std::string& text) const;
  struct Block {
    nn::LayerNorm ln_1, ln_2;
    nn::MultiHeadAttention attn;
    nn::Linear fc1, fc2;
  };
  std::unordered_map<std::string, int> vocab_;
  int max_words_ = 0;
  RowMatrixF token_embedding_, positional_;
  std::vector<Block> blocks_;
  nn::LayerNorm ln_final_;
  nn::Linear proj_;
};

}  // namespace unihm
