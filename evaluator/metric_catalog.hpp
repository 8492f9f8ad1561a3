#pragma once
// Every metric's stable name, direction, unit and display label, in the reference's print order.
// Tables, the terminal summary and the results JSON all read this one list.
#include <string>
#include <vector>

namespace unihm {

enum class MetricDirection { lower, higher, closer_to_ground_truth };

struct MetricInfo {
  std::string name;   // stable snake_case key of the results JSON
  MetricDirection direction;
  std::string unit;   // "" for unitless embedding-space values
  std::string label;  // column header, as papers print it
};

const std::vector<MetricInfo>& metric_catalog();
const MetricInfo& metric_info(const std::string& name);  // throws std::out_of_range if unknown
std::string direction_name(MetricDirection d);            // "lower" | "higher" | "closer_to_gt"
// "lower is better" | "higher is better" | "closer to ground truth is better": every help text and
// report states directions with these words.
std::string direction_words(MetricDirection d);
// The catalogue's metric names of one direction, comma-separated ("fid, matching_score, ..."), for help texts.
std::string metrics_with_direction(MetricDirection d);

}  // namespace unihm
