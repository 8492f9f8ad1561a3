#include "cli/report_output.hpp"

#include <fmt/format.h>

#include "reports/results_table.hpp"

namespace unihm::cli {

void emit_report(const ScoreReport& report, const RunLabels& labels, const std::string& out_path, int decimals) {
  for (const auto& w : report.warnings) fmt::print(stderr, "unihm-eval: warning: {}\n", w);
  const auto results = results_to_json(report, labels);
  fmt::print("{}, {} replications, seed {}, driver {}\n",
             evaluator_display_name(labels.evaluator.kind, labels.evaluator.sha256), report.settings.replications,
             report.settings.seed, report.driver);
  fmt::print("{}", render_text_table(results, decimals));
  for (const auto& w : report.warnings) fmt::print("warning: {}\n", w);  // under the table, where it is read
  if (!out_path.empty()) {
    write_results_json(out_path, results);
    fmt::print("results written to {}\n", out_path);
  }
}

}  // namespace unihm::cli
