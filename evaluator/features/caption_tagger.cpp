// Lexicon tagger for the synthetic captions. The lexicon lists lemmas with their Universal POS tag;
// word forms reach a lemma through a short irregular table or the -s/-es/-ing/-ed rules, tried in
// order and accepted when the candidate is a lexicon lemma. Tags follow the conventions of HumanML3D's
// token lists (spaCy): possessives (their) are DET, particles up/down/back are ADV, "left"/"right"
// are ADJ (the vectorizer's VIP lists override many of these anyway).
#include "evaluator/features/caption_tagger.hpp"

#include <algorithm>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace unihm::synthetic {
namespace {

// "NV": a noun and a verb (walk, kick, ...); resolved from the previous word.
const std::unordered_map<std::string, std::string>& lemma_lexicon() {
  static const std::unordered_map<std::string, std::string> lex = [] {
    std::unordered_map<std::string, std::string> t;
    auto add = [&t](const char* pos, std::initializer_list<const char*> words) {
      for (const char* w : words) t.emplace(w, pos);
    };
    add("DET", {"a", "an", "the", "both", "all", "their"});
    add("PRON", {"someone", "it", "them", "themselves"});
    add("NOUN", {"person", "man", "woman", "figure", "human", "pace", "line", "curve", "gait", "foot",
                 "speed", "place", "spot", "leg", "hand", "arm", "shoulder", "height", "level", "head",
                 "fist", "front", "side", "waist", "chair", "seat", "position", "knee", "time",
                 "degree", "circle", "way", "quarter"});
    add("NV", {"walk", "run", "jog", "turn", "jump", "kick", "bow", "squat", "punch", "step", "wave"});
    add("VERB", {"stroll", "move", "take", "veer", "dash", "sprint", "race", "break", "go", "trot",
                 "retreat", "shuffle", "make", "rotate", "stand", "pivot", "hop", "do", "leap",
                 "perform", "lift", "raise", "greet", "alternate", "throw", "box", "jab", "lower",
                 "put", "bring", "hold", "bend", "sit", "rise", "get", "crouch"});
    add("AUX", {"be"});
    add("ADV", {"forward", "slowly", "leisurely", "steadily", "quickly", "briskly", "straight", "ahead",
                "gradually", "very", "lightly", "carefully", "backwards", "backward", "sideways", "once",
                "twice", "slightly", "around", "up", "overhead", "then", "down", "back", "briefly",
                "deeply", "calmly", "abruptly", "halfway", "partially", "shallowly", "out"});
    add("ADJ", {"slow", "normal", "steady", "brisk", "quick", "fast", "moderate", "full", "easy", "light",
                "left", "right", "small", "little", "low", "big", "high", "slight", "deep", "half",
                "shallow"});
    add("ADP", {"at", "in", "to", "on", "with", "along", "into", "for", "by", "toward", "above", "over",
                "onto", "from"});
    add("NUM", {"zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
                "ninety"});
    add("CCONJ", {"and"});
    add("SCONJ", {"while"});
    add("INTJ", {"hello"});
    return t;
  }();
  return lex;
}

struct Form {
  const char* lemma;
  const char* pos;
};
const std::unordered_map<std::string, Form>& irregular_forms() {
  static const std::unordered_map<std::string, Form> t = {
      {"is", {"be", "AUX"}}, {"was", {"be", "AUX"}}, {"are", {"be", "AUX"}}, {"were", {"be", "AUX"}},
      {"does", {"do", "VERB"}}, {"did", {"do", "VERB"}}, {"goes", {"go", "VERB"}},
      {"went", {"go", "VERB"}}, {"feet", {"foot", "NOUN"}}, {"took", {"take", "VERB"}},
      {"got", {"get", "VERB"}}, {"rose", {"rise", "VERB"}}, {"threw", {"throw", "VERB"}},
      {"held", {"hold", "VERB"}}, {"brought", {"bring", "VERB"}}, {"ran", {"run", "VERB"}},
      {"sat", {"sit", "VERB"}}, {"stood", {"stand", "VERB"}}, {"made", {"make", "VERB"}},
  };
  return t;
}

// Words after which a noun/verb word is the verb: the subjects of the templates, "and", "then",
// and "side" (the verb "side steps").
bool verb_context(const std::string& previous) {
  static const std::unordered_set<std::string> t = {"person", "someone", "man", "woman", "figure",
                                                    "human", "and", "then", "side"};
  return t.count(previous) > 0;
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_vowel(char c) { return c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u'; }
bool ends_with(const std::string& w, const char* s) {
  const std::size_t n = std::char_traits<char>::length(s);
  return w.size() >= n && w.compare(w.size() - n, n, s) == 0;
}

// Candidate lemmas of an inflected form, best first, with the kind of inflection.
enum class Inflection { none, plural_or_3sg, ing, ed };
std::vector<std::pair<std::string, Inflection>> candidates(const std::string& w) {
  std::vector<std::pair<std::string, Inflection>> c;
  const std::size_t n = w.size();
  if (n > 3 && ends_with(w, "ies")) c.push_back({w.substr(0, n - 3) + "y", Inflection::plural_or_3sg});
  if (n > 2 && ends_with(w, "s") && !ends_with(w, "ss")) c.push_back({w.substr(0, n - 1), Inflection::plural_or_3sg});
  if (n > 3 && ends_with(w, "es")) c.push_back({w.substr(0, n - 2), Inflection::plural_or_3sg});
  for (const char* suf : {"ing", "ed"}) {
    const std::size_t k = std::char_traits<char>::length(suf);
    if (n <= k + 1 || !ends_with(w, suf)) continue;
    const Inflection inf = k == 3 ? Inflection::ing : Inflection::ed;
    const std::string stem = w.substr(0, n - k);
    c.push_back({stem, inf});
    if (stem.size() >= 2 && stem.back() == stem[stem.size() - 2] && !is_vowel(stem.back()))
      c.push_back({stem.substr(0, stem.size() - 1), inf});  // running -> run
    c.push_back({stem + "e", inf});                         // curving -> curve
  }
  return c;
}

// The rule lemma without a lexicon (for words it does not know).
std::string rule_lemma(const std::string& w) {
  const std::size_t n = w.size();
  if (n > 4 && ends_with(w, "ies")) return w.substr(0, n - 3) + "y";
  if (n > 4 && (ends_with(w, "ches") || ends_with(w, "shes") || ends_with(w, "sses") || ends_with(w, "xes") ||
                ends_with(w, "zes")))
    return w.substr(0, n - 2);
  if (n > 3 && ends_with(w, "s") && !ends_with(w, "ss") && !ends_with(w, "us") && !ends_with(w, "is"))
    return w.substr(0, n - 1);
  for (const char* suf : {"ing", "ed"}) {
    const std::size_t k = std::char_traits<char>::length(suf);
    if (n > k + 2 && ends_with(w, suf)) {
      std::string stem = w.substr(0, n - k);
      if (stem.size() >= 2 && stem.back() == stem[stem.size() - 2] && !is_vowel(stem.back()) &&
          stem.back() != 'l' && stem.back() != 's')
        stem.pop_back();
      return stem;
    }
  }
  return w;
}

struct Analysis {
  std::string lemma;
  std::string pos;  // may be "NV"
  Inflection inflection = Inflection::none;
  bool known = false;
};

Analysis analyse(const std::string& w) {
  Analysis a;
  if (!w.empty() && is_digit(w[0])) return {w, "NUM", Inflection::none, true};
  const auto& irr = irregular_forms();
  if (const auto it = irr.find(w); it != irr.end()) return {it->second.lemma, it->second.pos, Inflection::none, true};
  const auto& lex = lemma_lexicon();
  if (const auto it = lex.find(w); it != lex.end()) return {w, it->second, Inflection::none, true};
  for (const auto& c : candidates(w)) {
    const auto it = lex.find(c.first);
    if (it == lex.end()) continue;
    a = {c.first, it->second, c.second, true};
    if (c.second == Inflection::ing || c.second == Inflection::ed) a.pos = "VERB";  // participles
    return a;
  }
  return {rule_lemma(w), "X", Inflection::none, false};
}

// Lower-case runs of letters (ASCII letters and any non-ASCII byte) or of digits.
std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  int kind = 0;  // 0 none, 1 letters, 2 digits
  for (char ch : text) {
    const unsigned char u = static_cast<unsigned char>(ch);
    int k = 0;
    char c = ch;
    if (u >= 'A' && u <= 'Z') { k = 1; c = static_cast<char>(u - 'A' + 'a'); }
    else if ((u >= 'a' && u <= 'z') || u >= 0x80) k = 1;
    else if (is_digit(ch)) k = 2;
    if (k != kind && !cur.empty()) { out.push_back(cur); cur.clear(); }
    kind = k;
    if (k) cur += c;
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

}  // namespace

std::vector<CaptionToken> tag_caption(const std::string& text) {
  std::vector<CaptionToken> out;
  std::string previous;
  for (const std::string& w : split_words(text)) {
    Analysis a = analyse(w);
    if (a.pos == "NV") a.pos = verb_context(previous) ? "VERB" : "NOUN";
    out.push_back({a.lemma, a.pos});
    previous = w;
  }
  return out;
}

bool caption_lexicon_knows(const std::string& word) { return analyse(word).known; }

std::string caption_lemma(const std::string& word) { return analyse(word).lemma; }

std::vector<std::string> synthetic_vocabulary(const std::vector<std::string>& train_captions) {
  std::set<std::string> words = {"sos", "eos", "unk"};
  for (const auto& caption : train_captions)
    for (const auto& t : tag_caption(caption)) words.insert(t.word);
  return {words.begin(), words.end()};
}

std::vector<std::string> synthetic_vocabulary(const std::vector<std::vector<std::string>>& train_texts) {
  std::vector<std::string> flat;
  for (const auto& row : train_texts) flat.insert(flat.end(), row.begin(), row.end());
  return synthetic_vocabulary(flat);
}

}  // namespace unihm::synthetic
