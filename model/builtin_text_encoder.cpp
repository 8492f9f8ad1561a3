// The built-in word-vocabulary Transformer text encoder (see builtin_text_encoder.hpp).
#include "model/builtin_text_encoder.hpp"

#include <sstream>

#include "model/weight_reader.hpp"

namespace unihm {

namespace {
int count_blocks(const WeightReader& w) {
  int n = 0;
  while (w.has("layers." + std::to_string(n) + ".ln_1.weight")) ++n;
  return n;
}

bool word_byte(unsigned char c) {
  return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '\'' || c >= 0x80;
}
}  // namespace

BuiltinTextEncoder BuiltinTextEncoder::load(const SafetensorsFile& file) {
  const WeightReader w(file, "builtin_text.");
  BuiltinTextEncoder e;
  std::istringstream words(w.meta_string("builtin_text.vocab", ""));
  for (std::string word; words >> word;)
    if (!e.vocab_.emplace(word, 2 + static_cast<int>(e.vocab_.size())).second)
      throw WeightFileError(file.path(), "", "metadata 'builtin_text.vocab' repeats the word '" + word + "'");
  e.token_embedding_ = w.matrix("token_embedding.weight", 2 + static_cast<int>(e.vocab_.size()), -1);
  const int d = e.width();
  e.positional_ = w.matrix("positional_embedding", -1, d);
  e.max_words_ = w.meta_int("builtin_text.max_words", static_cast<int>(e.positional_.rows()) - 1);
  if (e.max_words_ < 0 || e.max_words_ + 1 > e.positional_.rows())
    throw WeightFileError(file.path(), "builtin_text.positional_embedding",
                          "has " + std::to_string(e.positional_.rows()) + " positions, max_words " +
                              std::to_string(e.max_words_) + " needs one more");
  const int layers = w.meta_int("builtin_text.layers", count_blocks(w));
  const int heads = w.meta_int("builtin_text.heads", 4);
  for (int i = 0; i < layers; ++i) {
    const WeightReader r = w.child("layers." + std::to_string(i));
    Block b;
    b.ln_1 = r.layer_norm("ln_1", d);
    b.attn = r.attention("attn", d, heads);
    b.ln_2 = r.layer_norm("ln_2", d);
    b.fc1 = r.linear("fc1", d, -1);
    b.fc2 = r.linear("fc2", b.fc1.out(), d);
    e.blocks_.push_back(std::move(b));
  }
  e.ln_final_ = w.layer_norm("ln_final", d);
  e.proj_ = w.linear("proj", d, -1);
  return e;
}

// The words the encoder reads: lowercased maximal runs of word bytes, at most max_words.
std::vector<std::string> BuiltinTextEncoder::words(const std::string& text) const {
  std::vector<std::string> out;
  std::string word;
  auto flush = [&] {
    if (!word.empty() && static_cast<int>(out.size()) < max_words_) out.push_back(word);
    word.clear();
  };
  for (char ch : text) {
    unsigned char c = static_cast<unsigned char>(ch);
    if (c >= 'A' && c <= 'Z') c += 'a' - 'A';
    if (word_byte(c)) word.push_back(static_cast<char>(c));
    else flush();
  }
  flush();
  return out;
}

std::vector<int> BuiltinTextEncoder::tokenize(const std::string& text) const {
  std::vector<int> ids{kCls};
  for (const auto& w : words(text)) {
    const auto it = vocab_.find(w);
    ids.push_back(it == vocab_.end() ? kUnk : it->second);
  }
  return ids;
}

std::vector<std::string> BuiltinTextEncoder::unknown_words(const std::string& text) const {
  std::vector<std::string> out;
  for (const auto& w : words(text))
    if (vocab_.find(w) == vocab_.end()) out.push_back(w);
  return out;
}

Eigen::RowVectorXf BuiltinTextEncoder::encode(const std::string& text) const {
  const std::vector<int> ids = tokenize(text);
  RowMatrixF x(static_cast<Eigen::Index>(ids.size()), width());
  for (std::size_t t = 0; t < ids.size(); ++t) x.row(t) = token_embedding_.row(ids[t]) + positional_.row(t);
  for (const Block& b : blocks_) {
    RowMatrixF h = x;
    b.ln_1.apply(h);
    x += b.attn.self_attention(h, false);
    h = x;
    b.ln_2.apply(h);
    RowMatrixF f = b.fc1(h);
    nn::gelu(f);
    x += b.fc2(f);
  }
  RowMatrixF cls = x.topRows(1);
  ln_final_.apply(cls);
  return proj_(cls).row(0);
}

}  // namespace unihm
