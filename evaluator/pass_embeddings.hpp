#pragma once
// Where a replication's embeddings come from. The protocol asks for "the motions of pass p" and "the
// captions chosen at pass p" (pass numbering: evaluator/protocol_draws.hpp); they are computed by the
// feature extractor from drawn crops and captions, or read back from shards (evaluator/shards.hpp).
#include <cstdint>

#include "evaluator/features/feature_extractor.hpp"
#include "evaluator/protocol_draws.hpp"
#include "metrics/fid.hpp"

namespace unihm {

struct ProtocolSettings;

class PassEmbeddings {
 public:
  virtual ~PassEmbeddings() = default;
  virtual bool has_texts() const = 0;
  virtual RowMatrixF motions(const MotionSet& set, int rep, std::uint64_t pass) = 0;
  // Embeddings of the captions of `texts_of` chosen by the draw of `pass`.
  virtual RowMatrixF texts(const MotionSet& texts_of, int rep, std::uint64_t pass) = 0;
  // Mean and covariance of motions(set, rep, pass); `embedded` is them when the caller has them
  // already. A cache of the ground truth (evaluator/reference_embeddings.hpp) answers from memory.
  virtual GaussianStats stats(const MotionSet& set, int rep, std::uint64_t pass, const RowMatrixF* embedded);
};

// Captions `choice` of `texts_of`, one per item ("" where none).
std::vector<std::string> chosen_captions(const MotionSet& texts_of, const std::vector<std::int64_t>& choice);

// The extractor over drawn crops and captions (what a plain run does).
class ComputedEmbeddings : public PassEmbeddings {
 public:
  ComputedEmbeddings(const FeatureExtractor& fx, ProtocolDraws& draws, const ProtocolSettings& settings)
      : fx_(fx), draws_(draws), settings_(settings) {}
  bool has_texts() const override { return fx_.embeds_text(); }
  RowMatrixF motions(const MotionSet& set, int rep, std::uint64_t pass) override;
  RowMatrixF texts(const MotionSet& texts_of, int rep, std::uint64_t pass) override;
  // The crops and captions of a pass, for every item (shards embed a slice of them).
  std::vector<Crop> crops(const MotionSet& set, int rep, std::uint64_t pass);
  std::vector<std::string> captions(const MotionSet& texts_of, int rep, std::uint64_t pass);

 private:
  const FeatureExtractor& fx_;
  ProtocolDraws& draws_;
  const ProtocolSettings& settings_;
};

}  // namespace unihm
