// The TextEncoder factory and the default batch loop (see text_encoder.hpp).
#include "model/text_encoder.hpp"

#include <stdexcept>

#include "model/builtin_text_encoder.hpp"
#include "model/clip_text.hpp"

namespace unihm {

RowMatrixF TextEncoder::encode_batch(const std::vector<std::string>& texts) const {
  RowMatrixF out(static_cast<Eigen::Index>(texts.size()), dim());
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < static_cast<int>(texts.size()); ++i) out.row(i) = encode(texts[i]);
  return out;
}

std::unique_ptr<TextEncoder> load_text_encoder(const SafetensorsFile& file, const std::string& bpe_path) {
  const auto& meta = file.metadata();
  const auto it = meta.find("text.encoder");
  std::string kind = it != meta.end() ? it->second
                     : file.has("text.token_embedding.weight") ? "clip"
                     : file.has("builtin_text.token_embedding.weight") ? "builtin"
                                                                     : "";
  if (kind.empty()) throw WeightFileError(file.path(), "", "no text encoder (metadata 'text.encoder' and its tensors are absent)");
  if (kind == "builtin") return std::make_unique<BuiltinTextEncoder>(BuiltinTextEncoder::load(file));
  if (kind != "clip")
    throw WeightFileError(file.path(), "", "metadata 'text.encoder' = '" + kind + "' is not 'clip' or 'builtin'");
  if (bpe_path.empty())
    throw std::invalid_argument(file.path() + ": the CLIP text encoder needs its BPE merges file (bpe_simple_vocab_16e6.txt.gz)");
  return std::make_unique<ClipTextEncoder>(file, bpe_path);
}

}  // namespace unihm
