#pragma once
// The results file every scoring run writes (README "Results file"); tables and history read
// only this. Key order is kept so the file reads top to bottom like the terminal table.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evaluator/protocol.hpp"

namespace unihm {

constexpr int kResultsFormatVersion = 1;

struct RunLabels {
  std::string dataset;           // e.g. "HumanML3D test" or "synthetic"
  std::string commit;            // git commit of the scored model, "" if not given
  std::string ground_truth_file;
  std::vector<std::string> model_files;     // parallel to the report's model rows
  std::vector<std::string> mm_files;        // "" where a model has no multimodality set
};

nlohmann::ordered_json results_to_json(const ScoreReport& report, const RunLabels& labels);
// Written to a temporary file beside `path` and renamed, so a failure leaves nothing half-written.
void write_results_json(const std::string& path, const nlohmann::ordered_json& results);

}  // namespace unihm
