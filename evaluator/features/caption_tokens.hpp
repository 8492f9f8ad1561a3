#pragma once
// The text side of the Guo et al. (T2M) evaluator: HumanML3D caption lines and their token lists,
// and the word vectorizer that turns a token list into the text encoder's input (docs/protocol.md 1.7,
// "Text tokens").
//
// A HumanML3D caption line (texts/<id>.txt, one line per caption) is
//     caption#word/POS word/POS ...#from#to
// e.g. "a man kicks with his left leg.#a/DET man/NOUN kick/VERB with/ADP his/DET left/ADJ leg/NOUN#0.0#0.0"
// The words of the token list are lemmas (kicks -> kick); from/to are seconds into the motion, and
// 0.0/0.0 (or NaN, which the data also uses) mean the whole motion.
//
// The word list of the GloVe subset (glove/our_vab_words.pkl + our_vab_idx.pkl in the T2M release) is
// read as a text file, one word per line, line k = row k of our_vab_data.npy. Export it once with
//   python3 -c "import pickle; d = pickle.load(open('glove/our_vab_idx.pkl', 'rb')); w = sorted(d, key=d.get); assert [d[x] for x in w] == list(range(len(w))); open('glove/our_vab_words.txt', 'w').write('\n'.join(w) + '\n')"
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace unihm {

struct CaptionToken {
  std::string word;  // as in the token list (a lemma in HumanML3D), matched verbatim
  std::string pos;   // the tag as written (VERB, NOUN, CCONJ, ...)
  bool operator==(const CaptionToken& o) const { return word == o.word && pos == o.pos; }
};

struct CaptionLine {
  std::string caption;
  std::vector<CaptionToken> tokens;
  float start = 0.0f;  // `from` as written; may be NaN
  float end = 0.0f;    // `to` as written; may be NaN
  // The reference's rule: NaN counts as 0, and from = to = 0 means the whole motion.
  bool covers_whole_motion() const;
};

// One line; surrounding whitespace, the line ending included, is ignored (the reference's strip()).
// Malformed lines throw InputError naming `file`,
// `line_number` (1-based; omitted when < 1) and the problem: not exactly four '#'-separated fields,
// a token without '/' or with an empty word or tag, a from/to that is not a number.
// Tokens are separated by spaces; runs of spaces do not make empty tokens.
CaptionLine parse_caption_line(const std::string& line, const std::string& file = "",
                               std::int64_t line_number = -1);
// Every non-blank line of `text` (a whole texts/<id>.txt); `file` labels errors.
std::vector<CaptionLine> parse_caption_text(const std::string& text, const std::string& file = "");
// Reads and parses a HumanML3D texts/<id>.txt file; a missing file is an InputError.
std::vector<CaptionLine> parse_caption_file(const std::string& path);

// "word/POS" -> token, split at the last '/'. Throws InputError (labelled `file`) when malformed.
CaptionToken parse_token(const std::string& text, const std::string& file = "");

// The 15 POS classes of the text encoder's one-hot, in order.
enum class PosClass : int {
  VERB = 0, NOUN, DET, ADP, NUM, AUX, PRON, ADJ, ADV,
  Loc_VIP, Body_VIP, Obj_VIP, Act_VIP, Desc_VIP, OTHER
};
constexpr int kNumPosClasses = 15;
constexpr int kDefaultMaxWords = 20;  // max_text_len: sentences have 20 + 2 slots

const char* pos_class_name(PosClass c);  // "VERB", ..., "Loc_VIP", ..., "OTHER"
// A tag -> its class; tags not among the 15 names (CCONJ, PUNCT, ...) -> OTHER. Case-sensitive.
PosClass pos_class_of_tag(const std::string& tag);
// The VIP list a word belongs to (the T2M word vectorizer's lists), or OTHER when none.
PosClass vip_class(const std::string& word);
// The class the vectorizer uses for a known word: its VIP class if any, else its tag's class.
PosClass pos_class(const std::string& word, const std::string& tag);

// Sentences of a batch, contiguous: word_vectors (n, slots, dim), pos_onehot (n, slots, 15),
// sent_lengths (n,), with slots = max_words + 2 (22).
struct EncodedSentences {
  std::int64_t n = 0;
  int slots = kDefaultMaxWords + 2;
  int dim = 0;
  std::vector<float> word_vectors;
  std::vector<float> pos_onehot;
  std::vector<std::int64_t> sent_lengths;  // feeds T2MEvaluator::text_embeddings directly
};

class WordVectorizer {
 public:
  // `vectors` row-major (words.size(), dim). Words must be distinct and non-empty, and "sos", "eos"
  // and "unk" must be among them (std::invalid_argument otherwise).
  WordVectorizer(std::vector<float> vectors, int dim, std::vector<std::string> words);
  // vectors: .npy (V, D) float (our_vab_data.npy); words: text, one word per line, line k = row k.
  // Problems (missing file, shape, V != number of lines, duplicate or missing words) are InputErrors.
  static WordVectorizer load(const std::string& vectors_npy, const std::string& words_txt);

  int dim() const { return dim_; }
  std::int64_t size() const { return static_cast<std::int64_t>(words_.size()); }
  const std::vector<std::string>& words() const { return words_; }
  const std::vector<float>& vectors() const { return vectors_; }
  std::int64_t index(const std::string& word) const;  // row of `word`, or -1
  bool contains(const std::string& word) const { return index(word) >= 0; }
  std::int64_t sos_row() const { return sos_; }
  std::int64_t eos_row() const { return eos_; }
  std::int64_t unk_row() const { return unk_; }

  // One token's (row, class), as the reference's __getitem__: a known word -> its row and
  // pos_class(word, tag); an unknown word -> the unk row and OTHER.
  std::pair<std::int64_t, PosClass> lookup(const CaptionToken& token) const;

  // The sentence layout of docs/protocol.md 1.7: [sos/OTHER] + the first max_words tokens +
  // [eos/OTHER], then unk/OTHER up to max_words + 2 slots. Writes (slots, dim) word vectors and
  // (slots, 15) one-hots; returns sent_len (sos..eos inclusive, at most max_words + 2).
  int sentence(const std::vector<CaptionToken>& tokens, float* word_vectors, float* pos_onehot,
               int max_words = kDefaultMaxWords) const;

  struct Sentence {
    std::vector<float> word_vectors;  // (slots, dim)
    std::vector<float> pos_onehot;    // (slots, 15)
    int sent_len = 0;
  };
  Sentence sentence(const std::vector<CaptionToken>& tokens, int max_words = kDefaultMaxWords) const;

  EncodedSentences encode_batch(const std::vector<std::vector<CaptionToken>>& batch,
                                int max_words = kDefaultMaxWords) const;

 private:
  int dim_ = 0;
  std::vector<float> vectors_;
  std::vector<std::string> words_;
  std::unordered_map<std::string, std::int64_t> row_;
  std::int64_t sos_ = -1, eos_ = -1, unk_ = -1;
};

}  // namespace unihm
