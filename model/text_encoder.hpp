#pragma once
// The text encoder the UniHM backbone conditions on: CLIP's text tower (clip_text.hpp) or the small
// built-in one (builtin_text_encoder.hpp), chosen by the weight file's metadata "text.encoder".
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "model/layers.hpp"
#include "model/safetensors.hpp"

namespace unihm {

class TextEncoder {
 public:
  virtual ~TextEncoder() = default;
  virtual int dim() const = 0;  // feature size
  virtual Eigen::RowVectorXf encode(const std::string& text) const = 0;
  // (n, dim); the default runs encode() per caption in parallel (each row independent).
  virtual RowMatrixF encode_batch(const std::vector<std::string>& texts) const;
  // Words of `text` the encoder reads as unknown (a word vocabulary's <unk>); none for byte-level BPE.
  virtual std::vector<std::string> unknown_words(const std::string& text) const { return {}; }
};

// "text.encoder" = "clip" (needs `bpe_path`, CLIP's merges file) or "builtin" ("" is fine). Without
// the key, the encoder whose tensors are present ("text.token_embedding.weight" or
// "builtin_text.token_embedding.weight"). WeightFileError when neither / an unknown value;
// std::invalid_argument when CLIP is chosen without a merges file.
std::unique_ptr<TextEncoder> load_text_encoder(const SafetensorsFile& file, const std::string& bpe_path);

}  // namespace unihm
