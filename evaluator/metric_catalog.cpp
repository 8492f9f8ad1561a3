#include "evaluator/metric_catalog.hpp"

#include <stdexcept>

namespace unihm {

const std::vector<MetricInfo>& metric_catalog() {
  // Order: Matching Score, R-precision, FID, Diversity, MultiModality (PROTOCOL.md 1.6).
  static const std::vector<MetricInfo> catalog = {
      {"matching_score", MetricDirection::lower, "", "MM Dist"},
      {"r_precision_top1", MetricDirection::higher, "", "R@1"},
      {"r_precision_top2", MetricDirection::higher, "", "R@2"},
      {"r_precision_top3", MetricDirection::higher, "", "R@3"},
      {"fid", MetricDirection::lower, "", "FID"},
      {"diversity", MetricDirection::closer_to_ground_truth, "", "Diversity"},
      {"multimodality", MetricDirection::higher, "", "MultiModality"},
  };
  return catalog;
}

const MetricInfo& metric_info(const std::string& name) {
  for (const auto& m : metric_catalog())
    if (m.name == name) return m;
  throw std::out_of_range("unknown metric '" + name + "'");
}

std::string direction_name(MetricDirection d) {
  switch (d) {
    case MetricDirection::lower: return "lower";
    case MetricDirection::higher: return "higher";
    case MetricDirection::closer_to_ground_truth: return "closer_to_gt";
  }
  return "";
}

}  // namespace unihm
