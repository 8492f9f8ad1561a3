#pragma once
// The learned Guo et al. evaluator behind the protocol's feature-extractor seam: motions become
// HumanML3D 263-d features (the set's `features` key, or derived from its joints), normalised with
// the evaluator file's meta.mean / meta.std, cropped, and embedded; captions become word vectors and
// POS one-hots. Embeddings are memoised per (set, item, crop) and per caption during a run: the
// protocol's crops take at most 12 distinct values per motion, so 20 replications never embed more.
// A crop's embedding is always computed in the same batch, all the protocol crops of its motion
// (a crop outside that rule, e.g. replayed, alone), so its bits depend neither on which crops a run
// drew nor on the cache: caching changes no number.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <unordered_map>

#include "evaluator/features/caption_tokens.hpp"
#include "evaluator/features/feature_extractor.hpp"
#include "evaluator/features/t2m_evaluator.hpp"

namespace unihm {

struct LearnedExtractorOptions {
  std::string weights;        // safetensors file (tools/convert_t2m_evaluator.py or the embedded one)
  std::string glove_vectors;  // our_vab_data.npy; with glove_words, overrides a vocabulary in the file
  std::string glove_words;    // one word per line, line k = row k
};

class LearnedExtractor : public FeatureExtractor {
 public:
  explicit LearnedExtractor(const LearnedExtractorOptions& options);
  std::string name() const override { return "t2m_evaluator"; }
  std::string weights_file() const override { return evaluator_.path(); }
  std::vector<float> normalisation() const override {
    std::vector<float> out = evaluator_.mean();
    out.insert(out.end(), evaluator_.std().begin(), evaluator_.std().end());
    return out;
  }
  int embedding_dim() const override { return evaluator_.embedding_dim(); }
  int min_frames() const override { return 4; }
  std::vector<std::int64_t> embeddable_lengths(const MotionSet& set) const override;
  RowMatrixF embed_motions(const MotionSet& set, const std::vector<Crop>& crops) const override;
  bool embeds_text() const override { return vectorizer_.has_value(); }
  RowMatrixF embed_texts(const std::vector<std::string>& captions) const override;
  void clear_cache() override;

 private:
  // Normalised features of a set, ragged: item i's lengths[i] frames start at row offsets[i].
  struct SetFeatures {
    std::vector<float> values;  // (sum of lengths, D)
    std::vector<std::int64_t> lengths, offsets;
  };
  const SetFeatures& features_of(const MotionSet& set) const;

  T2MEvaluator evaluator_;
  std::optional<WordVectorizer> vectorizer_;
  mutable std::map<const MotionSet*, SetFeatures> features_;
  mutable std::map<std::tuple<const MotionSet*, std::int64_t, std::int64_t, std::int64_t>, Eigen::RowVectorXf>
      motion_cache_;
  mutable std::unordered_map<std::string, Eigen::RowVectorXf> text_cache_;
};

// Tokens of a caption: a HumanML3D line ("caption#word/POS ...#from#to") gives its own tokens; plain
// text goes through the synthetic benchmark's tagger (meant for its template captions).
std::vector<CaptionToken> caption_tokens(const std::string& caption);

// Every crop Guo et al.'s rule can draw from `frames` frames (unit 4: at most 4 + 8 = 12).
std::vector<Crop> protocol_crops(std::int64_t frames, int unit = 4, int min_frames = 4);

}  // namespace unihm
