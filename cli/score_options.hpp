#pragma once
// The options `score` and `merge` share (merge must be given exactly what the shards were run with),
// and the inputs they load.
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "evaluator/features/feature_extractor.hpp"
#include "evaluator/physical/physical_metrics.hpp"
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
  // Plausibility checks and explicit conversions (evaluator/plausibility.hpp, evaluator/set_conversion.hpp).
  std::string units, up = "y";
  bool resample = false, no_plausibility_check = false;
  // Physical metrics (score only): folders default to objects/ and scenes/ beside --gt.
  std::string objects_dir, scenes_dir, body_model, sdf_grid = "exact", scene_out_of_bounds = "free";
  float contact_threshold = 0.05f;
  int proxy_points = 64;  // per capsule of the proxy body (the demo's tables use 8)
  bool chois_rotation = false, no_physical = false;
};

void add_protocol_options(CLI::App* cmd, ScoreOptions& o);
void add_physical_options(CLI::App* cmd, ScoreOptions& o);
// The physical options of a run (folders resolved); InputError naming the flag on a bad value.
PhysicalOptions physical_options(const ScoreOptions& o);
struct ScoreInputs;
// True when a set names objects or scenes and --no-physical is not given.
bool wants_physical(const ScoreOptions& o, const ScoreInputs& in);

// The sets of a run, loaded and validated, and what the protocol needs of them.
struct ScoreInputs {
  std::unique_ptr<FeatureExtractor> extractor;
  MotionSet gt;
  std::vector<MotionSet> gens, mms;
  std::vector<ModelInput> models;
  RunLabels labels;
  ProtocolSettings settings;
  std::vector<std::string> warnings;  // from the checks before scoring; they lead the report's warnings
};
std::unique_ptr<ScoreInputs> load_score_inputs(const ScoreOptions& o);

}  // namespace unihm::cli
