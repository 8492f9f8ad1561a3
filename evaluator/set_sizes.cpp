#include "evaluator/set_sizes.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "io/input_error.hpp"

namespace unihm {

namespace {
std::string file_of(const MotionSet& set, const std::string& label) { return set.source.empty() ? label : set.source; }

bool has_texts(const MotionSet& set) {
  return std::any_of(set.texts.begin(), set.texts.end(), [](const auto& t) { return !t.empty(); });
}

void check_fid_size(const MotionSet& set, std::int64_t items, const std::string& label, const FeatureExtractor& fx,
                    std::vector<std::string>& warnings) {
  if (items < 2)
    throw InputError(file_of(set, label), "joints",
                     fmt::format("{} item(s): FID needs at least 2 items (a covariance)", items));
  if (items <= fx.embedding_dim())
    warnings.push_back(fmt::format("{}: {} items for {}-d features: the covariance is singular; FID is still printed, "
                                   "as the reference scripts print it (scipy sqrtm of a singular product), but it is "
                                   "not a stable estimate (more than {} items needed)",
                                   label, items, fx.embedding_dim(), fx.embedding_dim()));
}
}  // namespace

std::vector<std::string> check_set_sizes(const MotionSet& gt, const std::vector<ModelInput>& models,
                                         const FeatureExtractor& fx, const ProtocolSettings& s) {
  std::vector<std::string> warnings;
  check_fid_size(gt, gt.num_motions, "ground truth", fx, warnings);
  const bool paired = s.driver == "paired";  // generated items are read with the ground truth's captions
  for (const auto& m : models) {
    const MotionSet& set = *m.motions;
    const std::int64_t items = s.max_generated > 0 ? std::min(s.max_generated, set.num_motions) : set.num_motions;
    check_fid_size(set, items, m.label, fx, warnings);
    if (!fx.embeds_text()) continue;
    const bool texts = paired ? has_texts(gt) : has_texts(set);
    if (!texts) {
      warnings.push_back(fmt::format("{}: no texts{}: R-precision and matching score need captions and are not "
                                     "computed ('-')",
                                     m.label, paired ? " in the ground truth" : ""));
    } else if (items < s.batch_size) {
      throw InputError(file_of(set, m.label), "joints",
                       fmt::format("{} items, fewer than the R-precision batch: R-precision needs at least {} items "
                                   "(--batch-size {})",
                                   items, s.batch_size, s.batch_size));
    }
  }
  return warnings;
}

}  // namespace unihm
