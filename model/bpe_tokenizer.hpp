#pragma once
// OpenAI CLIP's byte-level byte-pair tokenizer (the semantics of CLIP's simple_tokenizer.py), written
// from its published definition:
//   clean   : Unicode whitespace runs -> one space, strip, lowercase;
//   split   : <|startoftext|> | <|endoftext|> | 's|'t|'re|'ve|'m|'ll|'d | letters+ | one number |
//             [^space letter number]+   (leftmost match, alternatives in this order; spaces skipped);
//   bytes   : each piece's UTF-8 bytes -> the printable "byte-to-unicode" symbols, the last one
//             suffixed with "</w>";
//   merge   : repeatedly merge every occurrence of the adjacent pair with the lowest merge rank;
//   ids     : vocab = 256 byte symbols (byte_to_unicode order) + the same with "</w>" + one entry per
//             merge + <|startoftext|> + <|endoftext|> (49408 with OpenAI's file).
// tokenize() adds SOT / EOT, truncates to the context keeping EOT last (clip.tokenize(truncate=True))
// and pads with 0.
//
// Merges file: OpenAI's bpe_simple_vocab_16e6.txt.gz (gzip, detected by its magic bytes) or the same
// text unpacked, or Hugging Face's merges.txt (same format: a "#version" header line, then one
// "left right" pair per line). HF's vocab.json is not needed: CLIP's vocabulary is derived from the
// merge order (HF's vocab.json is exactly that derivation). At most 49152 - 256 - 2 = 48894 merges are
// read, as CLIP does.
//
// Differences from OpenAI's Python (documented, deliberate): ftfy.fix_text and html.unescape are not
// applied (ftfy is not available; captions rarely need them). Unicode letters / numbers / lowercase
// are exact (Unicode 14) for U+0000-U+07FF (Latin, Greek, Cyrillic, Armenian, Hebrew, Arabic, ...),
// Latin Extended Additional, Greek Extended, Hiragana / Katakana, CJK ideographs (Ext A + unified),
// Hangul syllables and the fullwidth forms; other code points count as "other" (neither letter nor
// number) and are not lowercased. Python's Final_Sigma rule (word-final capital sigma -> ς) is applied
// with "letter" standing for "cased". Invalid UTF-8 bytes become U+FFFD.
//
// Thread-safe: the BPE cache is guarded by a mutex.
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace unihm {

class BpeTokenizer {
 public:
  static constexpr int kContext = 77;        // CLIP's context length
  static constexpr int kMaxMerges = 48894;   // 49152 - 256 - 2, as CLIP reads its file

  // Reads a merges file (.gz or plain); std::invalid_argument naming the file (and line) when it is
  // missing, not gzip-decodable, lacks the header or has a malformed line.
  explicit BpeTokenizer(const std::string& merges_path);
  // From (left, right) pairs in rank order (symbols in byte-to-unicode form), e.g. for tests.
  explicit BpeTokenizer(const std::vector<std::pair<std::string, std::string>>& merges, std::string origin = "");

  // Token ids of a caption, without SOT / EOT.
  std::vector<int> encode(const std::string& text) const;
  // SOT + encode(text) + EOT, truncated to `context` (EOT kept last), zero-padded: `context` ids.
  std::vector<int> tokenize(const std::string& text, int context = kContext) const;

  int vocab_size() const { return eot_ + 1; }
  int sot() const { return sot_; }
  int eot() const { return eot_; }
  int merges() const { return static_cast<int>(ranks_.size()); }
  const std::string& path() const { return path_; }

 private:
  void build(const std::vector<std::pair<std::string, std::string>>& merges);
  std::vector<int> bpe_ids(const std::string& piece) const;  // piece in byte-to-unicode symbols

  std::string path_;
  std::unordered_map<std::string, int> encoder_;  // symbol string -> id
  std::unordered_map<std::string, int> ranks_;    // "left right" -> merge rank
  int sot_ = 0, eot_ = 0;
  struct Cache;
  std::shared_ptr<Cache> cache_;  // piece -> ids, shared by copies
};

}  // namespace unihm
