#include "evaluator/features/caption_tokens.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_set>
#include <utility>

#include "io/input_error.hpp"
#include "io/npy.hpp"

namespace unihm {
namespace {

const char* const kPosNames[kNumPosClasses] = {"VERB", "NOUN", "DET", "ADP", "NUM",
                                               "AUX", "PRON", "ADJ", "ADV", "Loc_VIP",
                                               "Body_VIP", "Obj_VIP", "Act_VIP", "Desc_VIP", "OTHER"};

// The VIP word lists of the T2M word vectorizer, in its lookup order (a word in two lists would take
// the first; none is).
const std::unordered_map<std::string, PosClass>& vip_table() {
  static const std::unordered_map<std::string, PosClass> table = [] {
    std::unordered_map<std::string, PosClass> t;
    const std::pair<PosClass, std::vector<const char*>> lists[] = {
        {PosClass::Loc_VIP,
         {"left", "right", "clockwise", "counterclockwise", "anticlockwise", "forward", "back",
          "backward", "up", "down", "straight", "curve"}},
        {PosClass::Body_VIP,
         {"arm", "chin", "foot", "feet", "face", "hand", "mouth", "leg", "waist", "eye", "knee",
          "shoulder", "thigh"}},
        {PosClass::Obj_VIP,
         {"stair", "dumbbell", "chair", "window", "floor", "car", "ball", "handrail", "baseball",
          "basketball"}},
        {PosClass::Act_VIP,
         {"walk", "run", "swing", "pick", "bring", "kick", "put", "squat", "throw", "hop", "dance",
          "jump", "turn", "stumble", "stop", "sit", "lift", "lower", "raise", "wash", "stand",
          "kneel", "stroll", "rub", "bend", "balance", "flap", "jog", "shuffle", "lean", "rotate",
          "spin", "spread", "climb"}},
        {PosClass::Desc_VIP,
         {"slowly", "carefully", "fast", "careful", "slow", "quickly", "happy", "angry", "sad",
          "happily", "angrily", "sadly"}},
    };
    for (const auto& list : lists)
      for (const char* w : list.second) t.emplace(w, list.first);  // emplace keeps the first list
    return t;
  }();
  return table;
}

std::string where(std::int64_t line_number) {
  return line_number >= 1 ? fmt::format("line {}: ", line_number) : std::string();
}

// Python's float() on a trimmed field: decimal, exponent, "nan", "inf" (any case).
bool parse_float(const std::string& field, float& out) {
  std::size_t b = 0, e = field.size();
  while (b < e && std::isspace(static_cast<unsigned char>(field[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(field[e - 1]))) --e;
  if (b == e) return false;
  const std::string s = field.substr(b, e - b);
  char* endp = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &endp);
  if (endp != s.c_str() + s.size()) return false;
  // strtod also accepts hex floats and "nan(...)"; Python does not, but neither occurs in the data.
  out = static_cast<float>(v);
  return true;
}

std::string shorten(const std::string& s) {
  return s.size() <= 60 ? s : s.substr(0, 57) + "...";
}

// Empty when the word list is usable, else the problem.
std::string word_list_problem(const std::vector<std::string>& words, bool from_file) {
  std::unordered_map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::string what = from_file ? fmt::format("line {}", i + 1) : fmt::format("word {}", i);
    if (words[i].empty()) return what + " is empty (one word per line, line k = row k)";
    auto ins = seen.emplace(words[i], i);
    if (!ins.second)
      return fmt::format("{} repeats the word '{}' of {} {}", what, words[i],
                         from_file ? "line" : "word", from_file ? ins.first->second + 1 : ins.first->second);
  }
  for (const char* special : {"sos", "eos", "unk"})
    if (!seen.count(special))
      return fmt::format("the vocabulary has no '{}' (the evaluator's sentences need sos, eos and unk)",
                         special);
  return {};
}

}  // namespace

bool CaptionLine::covers_whole_motion() const {
  const float f = std::isnan(start) ? 0.0f : start;
  const float t = std::isnan(end) ? 0.0f : end;
  return f == 0.0f && t == 0.0f;
}

CaptionToken parse_token(const std::string& text, const std::string& file) {
  const std::size_t slash = text.rfind('/');
  if (slash == std::string::npos)
    throw InputError(file, "", fmt::format("token '{}' has no '/' (expected word/POS)", shorten(text)));
  CaptionToken t{text.substr(0, slash), text.substr(slash + 1)};
  if (t.word.empty())
    throw InputError(file, "", fmt::format("token '{}' has an empty word (expected word/POS)", shorten(text)));
  if (t.pos.empty())
    throw InputError(file, "", fmt::format("token '{}' has an empty POS tag (expected word/POS)", shorten(text)));
  return t;
}

CaptionLine parse_caption_line(const std::string& raw, const std::string& file, std::int64_t line_number) {
  // As the reference's line.strip(): surrounding whitespace (and the line ending) is dropped.
  std::size_t b = 0, e = raw.size();
  while (b < e && std::isspace(static_cast<unsigned char>(raw[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(raw[e - 1]))) --e;
  const std::string line = raw.substr(b, e - b);
  const std::string at = where(line_number);

  std::vector<std::string> fields;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t h = line.find('#', pos);
    fields.push_back(line.substr(pos, h == std::string::npos ? std::string::npos : h - pos));
    if (h == std::string::npos) break;
    pos = h + 1;
  }
  if (fields.size() != 4)
    throw InputError(file, "",
                     fmt::format("{}expected 4 '#'-separated fields (caption#word/POS ...#from#to), "
                                 "found {}: '{}'",
                                 at, fields.size(), shorten(line)));

  CaptionLine out;
  out.caption = fields[0];
  const std::string& toks = fields[1];
  std::size_t i = 0;
  while (i < toks.size()) {
    while (i < toks.size() && toks[i] == ' ') ++i;
    if (i >= toks.size()) break;
    std::size_t j = toks.find(' ', i);
    if (j == std::string::npos) j = toks.size();
    const std::string tok = toks.substr(i, j - i);
    i = j;
    const std::size_t slash = tok.rfind('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == tok.size()) {
      const char* problem = slash == std::string::npos ? "has no '/'"
                            : slash == 0               ? "has an empty word"
                                                       : "has an empty POS tag";
      throw InputError(file, "",
                       fmt::format("{}token {} '{}' {} (expected word/POS)", at, out.tokens.size() + 1,
                                   shorten(tok), problem));
    }
    out.tokens.push_back({tok.substr(0, slash), tok.substr(slash + 1)});
  }
  if (!parse_float(fields[2], out.start))
    throw InputError(file, "", fmt::format("{}'from' tag '{}' is not a number", at, shorten(fields[2])));
  if (!parse_float(fields[3], out.end))
    throw InputError(file, "", fmt::format("{}'to' tag '{}' is not a number", at, shorten(fields[3])));
  return out;
}

std::vector<CaptionLine> parse_caption_text(const std::string& text, const std::string& file) {
  std::vector<CaptionLine> out;
  std::size_t pos = 0;
  std::int64_t number = 0;
  // A UTF-8 byte order mark is skipped.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) pos = 3;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++number;
    bool blank = true;
    for (char c : line) blank = blank && std::isspace(static_cast<unsigned char>(c));
    if (blank) continue;
    out.push_back(parse_caption_line(line, file, number));
  }
  return out;
}

std::vector<CaptionLine> parse_caption_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open the caption file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_caption_text(ss.str(), path);
}

const char* pos_class_name(PosClass c) {
  const int i = static_cast<int>(c);
  return i >= 0 && i < kNumPosClasses ? kPosNames[i] : "OTHER";
}

PosClass pos_class_of_tag(const std::string& tag) {
  for (int i = 0; i < kNumPosClasses; ++i)
    if (tag == kPosNames[i]) return static_cast<PosClass>(i);
  return PosClass::OTHER;
}

PosClass vip_class(const std::string& word) {
  const auto& t = vip_table();
  const auto it = t.find(word);
  return it == t.end() ? PosClass::OTHER : it->second;
}

PosClass pos_class(const std::string& word, const std::string& tag) {
  const PosClass v = vip_class(word);
  return v != PosClass::OTHER ? v : pos_class_of_tag(tag);
}

// ---------------------------------------------------------------------------------------------
// WordVectorizer

WordVectorizer::WordVectorizer(std::vector<float> vectors, int dim, std::vector<std::string> words)
    : dim_(dim), vectors_(std::move(vectors)), words_(std::move(words)) {
  if (dim_ <= 0) throw std::invalid_argument("WordVectorizer: the vector dimension must be positive");
  if (vectors_.size() != words_.size() * static_cast<std::size_t>(dim_))
    throw std::invalid_argument(fmt::format(
        "WordVectorizer: {} vector values do not make {} words x {} dims", vectors_.size(), words_.size(), dim_));
  const std::string problem = word_list_problem(words_, false);
  if (!problem.empty()) throw std::invalid_argument("WordVectorizer: " + problem);
  row_.reserve(words_.size());
  for (std::size_t i = 0; i < words_.size(); ++i) row_.emplace(words_[i], static_cast<std::int64_t>(i));
  sos_ = row_.at("sos");
  eos_ = row_.at("eos");
  unk_ = row_.at("unk");
}

WordVectorizer WordVectorizer::load(const std::string& vectors_npy, const std::string& words_txt) {
  const NpyArray arr = load_npy(vectors_npy);
  if (!arr.is_floating())
    throw InputError(vectors_npy, "", fmt::format("word vectors must be float32 (V, D), got dtype {}", arr.dtype_name()));
  if (arr.shape.size() != 2 || arr.shape[0] < 1 || arr.shape[1] < 1) {
    std::string shape;
    for (std::size_t i = 0; i < arr.shape.size(); ++i) shape += (i ? ", " : "") + std::to_string(arr.shape[i]);
    throw InputError(vectors_npy, "", fmt::format("word vectors must have shape (V, D), got ({})", shape));
  }

  std::ifstream in(words_txt, std::ios::binary);
  if (!in) throw InputError(words_txt, "", "cannot open the word list (one word per line, line k = row k)");
  std::vector<std::string> words;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    words.push_back(line);
  }
  if (words.empty()) throw InputError(words_txt, "", "the word list is empty");
  if (!words[0].empty() && static_cast<unsigned char>(words[0][0]) == 0x80)
    throw InputError(words_txt, "", "this looks like a pickle, not a text word list; export it first (see caption_tokens.hpp)");
  if (!words.empty() && words[0].compare(0, 3, "\xEF\xBB\xBF") == 0) words[0].erase(0, 3);
  if (static_cast<std::int64_t>(words.size()) != arr.shape[0])
    throw InputError(words_txt, "",
                     fmt::format("{} words for {} vectors in {} (line k must name row k)", words.size(),
                                 arr.shape[0], vectors_npy));
  const std::string problem = word_list_problem(words, true);
  if (!problem.empty()) throw InputError(words_txt, "", problem);
  return WordVectorizer(arr.to_float32(), static_cast<int>(arr.shape[1]), std::move(words));
}

std::int64_t WordVectorizer::index(const std::string& word) const {
  const auto it = row_.find(word);
  return it == row_.end() ? -1 : it->second;
}

std::pair<std::int64_t, PosClass> WordVectorizer::lookup(const CaptionToken& token) const {
  const std::int64_t r = index(token.word);
  if (r < 0) return {unk_, PosClass::OTHER};
  return {r, pos_class(token.word, token.pos)};
}

int WordVectorizer::sentence(const std::vector<CaptionToken>& tokens, float* word_vectors,
                             float* pos_onehot, int max_words) const {
  if (max_words < 0) throw std::invalid_argument("WordVectorizer::sentence: max_words must be >= 0");
  const int slots = max_words + 2;
  const int used = static_cast<int>(std::min<std::size_t>(tokens.size(), static_cast<std::size_t>(max_words)));
  std::fill(pos_onehot, pos_onehot + static_cast<std::size_t>(slots) * kNumPosClasses, 0.0f);
  auto put = [&](int slot, std::int64_t row, PosClass c) {
    std::memcpy(word_vectors + static_cast<std::size_t>(slot) * dim_,
                vectors_.data() + static_cast<std::size_t>(row) * dim_, sizeof(float) * dim_);
    pos_onehot[static_cast<std::size_t>(slot) * kNumPosClasses + static_cast<int>(c)] = 1.0f;
  };
  // sos/eos/unk go through the same lookup as any token ("sos/OTHER" etc.): their rows, OTHER.
  put(0, sos_, PosClass::OTHER);
  for (int i = 0; i < used; ++i) {
    const auto rc = lookup(tokens[static_cast<std::size_t>(i)]);
    put(1 + i, rc.first, rc.second);
  }
  put(used + 1, eos_, PosClass::OTHER);
  for (int s = used + 2; s < slots; ++s) put(s, unk_, PosClass::OTHER);
  return used + 2;
}

WordVectorizer::Sentence WordVectorizer::sentence(const std::vector<CaptionToken>& tokens, int max_words) const {
  if (max_words < 0) throw std::invalid_argument("WordVectorizer::sentence: max_words must be >= 0");
  Sentence s;
  s.word_vectors.resize(static_cast<std::size_t>(max_words + 2) * dim_);
  s.pos_onehot.resize(static_cast<std::size_t>(max_words + 2) * kNumPosClasses);
  s.sent_len = sentence(tokens, s.word_vectors.data(), s.pos_onehot.data(), max_words);
  return s;
}

EncodedSentences WordVectorizer::encode_batch(const std::vector<std::vector<CaptionToken>>& batch,
                                              int max_words) const {
  if (max_words < 0) throw std::invalid_argument("WordVectorizer::encode_batch: max_words must be >= 0");
  EncodedSentences out;
  out.n = static_cast<std::int64_t>(batch.size());
  out.slots = max_words + 2;
  out.dim = dim_;
  const std::size_t wv = static_cast<std::size_t>(out.slots) * dim_;
  const std::size_t ph = static_cast<std::size_t>(out.slots) * kNumPosClasses;
  out.word_vectors.resize(batch.size() * wv);
  out.pos_onehot.resize(batch.size() * ph);
  out.sent_lengths.resize(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i)
    out.sent_lengths[i] = sentence(batch[i], out.word_vectors.data() + i * wv, out.pos_onehot.data() + i * ph, max_words);
  return out;
}

}  // namespace unihm
