#include "evaluator/results_json.hpp"

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "io/input_error.hpp"
#include "evaluator/metric_catalog.hpp"
#include "io/text_file.hpp"

namespace unihm {

namespace {
using json = nlohmann::ordered_json;

json nullable(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

json protocol_json(const ScoreReport& r) {
  const auto& s = r.settings;
  return json{{"driver", r.driver},
              {"replications", s.replications},
              {"seed", s.seed},
              {"batch_size", s.batch_size},
              {"diversity_times", s.diversity_times},
              {"multimodality_times", s.multimodality_times},
              {"random_crops", s.random_crops},
              {"crop_unit", s.crop_unit},
              {"features", r.features},
              {"evaluator_file", nullable(r.weights_file)},
              {"evaluator_sha256", nullptr}};
}

json row_json(const ScoredRow& row) {
  json metrics = json::object();
  for (const auto& m : row.metrics) {
    const auto& info = metric_info(m.name);
    metrics[m.name] = json{{"direction", direction_name(info.direction)},
                           {"unit", info.unit},
                           {"values", m.values},
                           {"mean", m.summary.mean},
                           {"ci95", m.summary.ci95}};
  }
  return json{{"model", row.label}, {"ground_truth", row.ground_truth}, {"metrics", metrics}};
}
}  // namespace

nlohmann::ordered_json results_to_json(const ScoreReport& report, const RunLabels& labels) {
  json inputs{{"ground_truth", nullable(labels.ground_truth_file)}, {"models", json::array()}};
  for (std::size_t i = 0; i < labels.model_files.size(); ++i)
    inputs["models"].push_back(
        json{{"file", labels.model_files[i]},
             {"multimodality_file", nullable(i < labels.mm_files.size() ? labels.mm_files[i] : "")}});
  json rows = json::array();
  for (const auto& row : report.rows) rows.push_back(row_json(row));
  return json{{"format", "unihm-eval results"},
              {"format_version", kResultsFormatVersion},
              {"tool_version", UNIHM_VERSION},
              {"created_utc", utc_now()},
              {"dataset", nullable(labels.dataset)},
              {"commit", nullable(labels.commit)},
              {"protocol", protocol_json(report)},
              {"inputs", inputs},
              {"rows", rows},
              {"warnings", report.warnings}};
}

void write_results_json(const std::string& path, const nlohmann::ordered_json& results) {
  write_text_atomically(path, results.dump(2) + "\n");
}

}  // namespace unihm
