#pragma once
// The options `score` and `merge` share (merge must be given exactly what the shards were run with),
// and the inputs they load.
#include <memory>
#include <string>
#include <vector>

#include "evaluator/cli/commands.hpp"
#include "evaluator/feature_extractor.hpp"
#include "evaluator/protocol.hpp"
#include "evaluator/results_json.hpp"

namespace unihm::cli {

struct ScoreOptions {
  std::string gt, features = "kinetic", out, dataset, commit, driver = "t2m", replay, dump_draws, glove_vectors,
      glove_words, shard;
  std::vector<std::string> gen, labels, mm;
  ProtocolSettings protocol;
  bool no_crops = false, quiet = false;
  int decimals = 3;
};

void add_protocol_options(CLI::App* cmd, ScoreOptions& o);

// The sets of a run, loaded and validated, and what the protocol needs of them.
struct ScoreInputs {
  std::unique_ptr<FeatureExtractor> extractor;
  MotionSet gt;
  std::vector<MotionSet> gens, mms;
  std::vector<ModelInput> models;
  RunLabels labels;
  ProtocolSettings settings;
};
std::unique_ptr<ScoreInputs> load_score_inputs(const ScoreOptions& o);

}  // namespace unihm::cli
