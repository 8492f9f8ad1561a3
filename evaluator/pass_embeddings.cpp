#include "evaluator/pass_embeddings.hpp"

#include "evaluator/protocol.hpp"

namespace unihm {

std::vector<std::string> chosen_captions(const MotionSet& texts_of, const std::vector<std::int64_t>& choice) {
  std::vector<std::string> out(choice.size());
  for (std::size_t i = 0; i < choice.size(); ++i)
    if (choice[i] >= 0 && choice[i] < static_cast<std::int64_t>(texts_of.texts[i].size()))
      out[i] = texts_of.texts[i][choice[i]];
  return out;
}

GaussianStats PassEmbeddings::stats(const MotionSet& set, int rep, std::uint64_t pass, const RowMatrixF* embedded) {
  return gaussian_stats(embedded ? *embedded : motions(set, rep, pass));
}

std::vector<Crop> ComputedEmbeddings::crops(const MotionSet& set, int rep, std::uint64_t pass) {
  const auto lengths = fx_.embeddable_lengths(set);
  return settings_.random_crops ? draws_.crops(lengths, rep, pass, settings_.crop_unit, fx_.min_frames())
                                : full_length_crops(lengths);
}

std::vector<std::string> ComputedEmbeddings::captions(const MotionSet& texts_of, int rep, std::uint64_t pass) {
  return chosen_captions(texts_of, draws_.captions(texts_of, rep, pass));
}

RowMatrixF ComputedEmbeddings::motions(const MotionSet& set, int rep, std::uint64_t pass) {
  return fx_.embed_motions(set, crops(set, rep, pass));
}

RowMatrixF ComputedEmbeddings::texts(const MotionSet& texts_of, int rep, std::uint64_t pass) {
  return fx_.embed_texts(captions(texts_of, rep, pass));
}

}  // namespace unihm
