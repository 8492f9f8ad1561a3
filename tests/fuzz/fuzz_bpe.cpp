// CLIP's BPE merges file, plain and gzip-compressed, then a caption through the merges.
#include <stdexcept>

#include "model/bpe_tokenizer.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool gz = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const std::string path = unihm::fuzz::write_input(data, size, gz ? "merges.txt.gz" : "merges.txt");
  // The tokenizer documents std::invalid_argument (naming file and line) for a bad merges file.
  unihm::fuzz::refused_only_or<std::invalid_argument>([&] {
    const unihm::BpeTokenizer bpe(path);
    bpe.tokenize("a person walks forward, then turns left! 12 x");
  });
  return 0;
}
