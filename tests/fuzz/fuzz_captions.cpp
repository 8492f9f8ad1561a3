// HumanML3D caption lines ("text#word/TAG ...#start#end") and GloVe word lists. Input: caption text,
// a NUL byte, then a word list (for a fixed 4-row vector file).
#include <algorithm>

#include "evaluator/features/caption_tokens.hpp"
#include "io/npy.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto* end = data + size;
  const auto* nul = std::find(data, end, std::uint8_t{0});
  const std::string captions(reinterpret_cast<const char*>(data), static_cast<std::size_t>(nul - data));
  unihm::fuzz::refused_only([&] { unihm::parse_caption_text(captions, "captions.txt"); });
  if (nul == end) return 0;
  static const std::string vectors = [] {
    const float v[4 * 3] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
    const std::string p = (unihm::fuzz::folder() / "vectors.npy").string();
    unihm::save_npy(p, unihm::NpyArray::from_float32({4, 3}, v));
    return p;
  }();
  const std::string words = unihm::fuzz::write_input(nul + 1, static_cast<std::size_t>(end - nul - 1), "words.txt");
  unihm::fuzz::refused_only([&] {
    const auto wv = unihm::WordVectorizer::load(vectors, words);
    for (const auto& w : wv.words()) wv.index(w);
  });
  return 0;
}
