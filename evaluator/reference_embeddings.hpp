#pragma once
// The ground truth's side of the protocol, computed once and kept: per replication, the embeddings
// of its own row's pass (1), their mean and covariance, the reference pass's (0) mean and covariance,
// and the embeddings of the captions drawn at pass 1. Crops and captions are counter-based
// (evaluator/random_streams.hpp), so a pass's embeddings depend only on (seed, replication, pass):
// a training loop scoring each epoch's samples re-embeds only them, and the numbers equal a plain
// run_protocol bit for bit. The cache can be saved with the ground truth's hash and read back.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "evaluator/pass_embeddings.hpp"
#include "evaluator/protocol.hpp"

namespace unihm {

// FNV-1a 64 of the arrays that define a motion set for the protocol (joints, lengths, fps, texts).
std::string motion_set_hash(const MotionSet& set);

class ReferenceEmbeddings : public PassEmbeddings {
 public:
  // Fits `fx` on `ground_truth`; both must outlive this object.
  ReferenceEmbeddings(const MotionSet& ground_truth, FeatureExtractor& fx);
  // Drops what was cached for other crop settings (seed, random_crops, crop_unit), then computes
  // every pass `settings` needs for its replications that is not cached yet.
  void prepare(const ProtocolSettings& settings);
  const std::string& ground_truth_hash() const { return hash_; }

  // Embeddings and statistics: the ground truth's from the cache, any other set's computed.
  bool has_texts() const override { return fx_.embeds_text(); }
  RowMatrixF motions(const MotionSet& set, int rep, std::uint64_t pass) override;
  RowMatrixF texts(const MotionSet& texts_of, int rep, std::uint64_t pass) override;
  GaussianStats stats(const MotionSet& set, int rep, std::uint64_t pass, const RowMatrixF* embedded) override;

  // .npz with the hash, the extractor's name and the crop settings; load() throws InputError (file
  // and key named) when the file was made for another ground truth, extractor or format.
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  using Key = std::pair<int, std::uint64_t>;  // (replication, pass)
  struct CropSettings {
    std::uint32_t seed = 0;
    bool random_crops = true;
    int crop_unit = 4;
    bool operator==(const CropSettings& o) const {
      return seed == o.seed && random_crops == o.random_crops && crop_unit == o.crop_unit;
    }
  };
  ComputedEmbeddings& computed();
  bool is_ground_truth(const MotionSet& set) const { return &set == &gt_; }

  const MotionSet& gt_;
  FeatureExtractor& fx_;
  std::string hash_;
  CropSettings crops_;
  ProtocolSettings computed_settings_;
  std::unique_ptr<ProtocolDraws> draws_;
  std::unique_ptr<ComputedEmbeddings> computed_;
  std::map<Key, RowMatrixF> motions_, texts_;
  std::map<Key, GaussianStats> stats_;
};

}  // namespace unihm
