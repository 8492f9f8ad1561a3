#pragma once
// What every scoring verb does at the end: warnings to stderr, the table to stdout, the JSON to --out.
#include <string>

#include "evaluator/results_json.hpp"

namespace unihm::cli {

void emit_report(const ScoreReport& report, const RunLabels& labels, const std::string& out_path, int decimals);

}  // namespace unihm::cli
