#pragma once
// Terminal tables of results JSON (one row per model, ground truth first, "mean±ci95" cells), in
// the reference's metric order. Paper formats (Markdown, LaTeX, CSV) build on the same columns.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace unihm {

// Metric names present in any row, in metric_catalog() order.
std::vector<std::string> table_columns(const nlohmann::ordered_json& results);

std::string render_text_table(const nlohmann::ordered_json& results, int decimals = 3);

}  // namespace unihm
