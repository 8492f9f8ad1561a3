#pragma once
// Result history per commit: results JSON files go into one SQLite database,
// one run per add, so a CI job can ask "did FID regress against commit X?" and plot a metric over
// commits.
//
// Schema (version kHistorySchemaVersion, in table schema_version):
//   runs(id, "commit", added_utc, dataset, tool_version, results_sha256, protocol JSON)
//   rows(id, run -> runs, position, model, ground_truth)
//   row_metrics(row -> rows, metric, direction, unit, mean, ci95)       one per (row, metric)
//   "values"(row, metric -> row_metrics, replication, value)            one per replication
// Foreign keys are on and cascade; every add is one transaction (WAL journal, synchronous FULL), so a
// process killed mid-add leaves either the whole run or nothing.
//
// Decision rule of check() (the replications' 95% confidence intervals must say the change is real):
//   lower is better:   regression when new_mean - ref_mean > ci95_new + ci95_ref
//   higher is better:  regression when ref_mean - new_mean > ci95_new + ci95_ref
//   closer to gt:      the same as lower, on the distance to the run's ground-truth row,
//                      d_i = |value_i - gt_i| per replication (mean and ci95 of d as the tool computes them)
// i.e. the two intervals mean +- ci95 do not overlap, in the bad direction. The mirror is an improvement;
// anything else is "no significant change".
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

struct sqlite3;

namespace unihm {

constexpr int kHistorySchemaVersion = 1;

struct HistoryRun {
  std::int64_t id = 0;
  std::string commit, added_utc, dataset, tool_version, results_sha256;
  nlohmann::ordered_json protocol;
};

struct HistoryPoint {
  std::int64_t run = 0;
  std::string commit, added_utc;
  double mean = 0, ci95 = 0;    // NaN when the results file had no value
  std::vector<double> values;   // per replication
  double gt_mean = 0;           // the run's ground-truth row's mean for this metric, NaN when none
};

struct HistorySeries {
  std::string metric, model, direction, unit;  // direction: "lower" | "higher" | "closer_to_gt"
  std::vector<HistoryPoint> points;             // insertion order
};

struct CheckDecision {
  std::string metric, model, direction, unit;
  std::int64_t new_run = 0, ref_run = 0;
  std::string new_commit, ref_commit;
  int new_replications = 0, ref_replications = 0;
  // The compared quantity: the metric itself, or for closer_to_gt the distance to the ground truth.
  double new_mean = 0, new_ci95 = 0, ref_mean = 0, ref_ci95 = 0;
  double worse_by = 0;    // how much worse the new run is (new - ref for lower/closer_to_gt, ref - new for higher)
  double threshold = 0;   // ci95_new + ci95_ref
  bool regression = false, improvement = false;
  std::string verdict;    // "regression" | "improvement" | "no significant change"
  std::string rule;       // the rule in words, for the terminal
};

class History {
 public:
  // Opens (create: creates when missing or empty) a history database. Throws InputError naming `path`
  // when it is missing (create false), not an SQLite file, an SQLite file of something else, or of a
  // newer schema.
  static History open(const std::string& path, bool create);
  History(History&&) noexcept;
  History& operator=(History&&) noexcept;
  ~History();

  // Checks a results JSON (format "unihm-eval results", format_version 1) and throws InputError naming
  // `source` and the key when it is not one, or when `only_model` is given and no row has that label.
  // add() calls it first.
  static void validate_results(const nlohmann::ordered_json& results, const std::string& source,
                               const std::string& only_model = "");

  // Records one results file as a run of `commit`, in one transaction; returns the run id. `only_model`
  // (when not empty) keeps that row and the ground-truth rows. `results_sha256` defaults to the sha256
  // of results.dump(). Adding the same results twice for the same commit is refused.
  std::int64_t add(const nlohmann::ordered_json& results, const std::string& commit,
                   const std::string& source = "<results>", const std::string& only_model = "",
                   std::string results_sha256 = "");

  std::vector<HistoryRun> runs() const;
  // The model "" means the first non-ground-truth row of the newest run.
  std::string default_model() const;
  HistorySeries series(const std::string& metric, const std::string& model = "") const;
  // Compares the newest run with `against`: a commit sha or unique prefix in the database (its newest run
  // before the newest run), or "previous" (the run before the newest that has the model and metric).
  CheckDecision check(const std::string& metric, const std::string& model, const std::string& against) const;

  // log_scale: the y axis in decades (refused unless every value is positive). The legend sits beside the plot.
  std::string plot_svg(const std::string& metric, const std::string& model = "", bool log_scale = false) const;
  std::string plot_html(const std::string& metric, const std::string& model = "", bool log_scale = false) const;

  const std::string& path() const { return path_; }

 private:
  History(std::string path, sqlite3* db);
  std::string resolve_model(const std::string& model) const;
  std::string path_;
  sqlite3* db_ = nullptr;
};

// The FID-over-commits figure for reports: an inline <svg> of `metric` for `model` ("" = the first
// non-ground-truth row of the newest run), read from the history at db_path (never created).
std::string history_plot_svg(const std::string& db_path, const std::string& metric, const std::string& model = "");

std::string sha256_hex(const std::string& bytes);

// `git rev-parse --verify REV^{commit}` in `cwd` ("" = the current directory), run without a shell;
// the full sha, or nothing when git fails or does not know the revision.
std::optional<std::string> git_resolve_commit(const std::string& rev, const std::string& cwd = "");


std::string format_check_decision(const CheckDecision& d);  // the lines `track check` prints

}  // namespace unihm
