#pragma once
// Tokens for the synthetic benchmark's template captions (captions.cpp), in the form of HumanML3D's
// token lists (lemma + Universal POS tag), so one WordVectorizer path serves both.
//
// A small lexicon tagger, not a general one: it knows every word the caption generator can produce.
// Lower-case, split into maximal runs of letters or of digits (punctuation and hyphens separate and
// are dropped, as HumanML3D's lists drop punctuation), lemma for -s/-es/-ing/-ed forms and the
// irregulars that occur (is/was -> be, does -> do, feet -> foot, ...). Words that are both a noun
// and a verb (walk, steps, kicks, ...) are verbs right after the subject or "and"/"then", else nouns;
// -ing forms are verbs. A word the lexicon does not know gets the tag "X" (which the vectorizer maps
// to OTHER) and a rule-based lemma.
#include <string>
#include <vector>

#include "evaluator/features/caption_tokens.hpp"

namespace unihm::synthetic {

// The caption's tokens (word = lemma, pos = Universal tag: VERB, NOUN, DET, ADP, NUM, AUX, PRON, ADJ,
// ADV, CCONJ, SCONJ, INTJ; "X" for a word outside the lexicon).
std::vector<CaptionToken> tag_caption(const std::string& text);

// True when the lower-case word form (e.g. "walks", "45") is covered by the lexicon.
bool caption_lexicon_knows(const std::string& word);

// The rule lemma of a lower-case word form (the lexicon's when it knows the word).
std::string caption_lemma(const std::string& word);

// The synthetic vocabulary: every lemma of the captions plus "sos", "eos", "unk", sorted
// (byte order), without repeats. Pass the TRAIN split's captions.
std::vector<std::string> synthetic_vocabulary(const std::vector<std::string>& train_captions);
std::vector<std::string> synthetic_vocabulary(const std::vector<std::vector<std::string>>& train_texts);

}  // namespace unihm::synthetic
