#include "evaluator/metric_catalog.hpp"

#include <stdexcept>

namespace unihm {

const std::vector<MetricInfo>& metric_catalog() {
  // Order: Matching Score, R-precision, FID, Diversity, MultiModality (docs/protocol.md 1.6), then the
  // physical metrics.
  static const std::vector<MetricInfo> catalog = {
      {"matching_score", MetricDirection::lower, "", "MM Dist"},
      {"r_precision_top1", MetricDirection::higher, "", "R@1"},
      {"r_precision_top2", MetricDirection::higher, "", "R@2"},
      {"r_precision_top3", MetricDirection::higher, "", "R@3"},
      {"fid", MetricDirection::lower, "", "FID"},
      {"diversity", MetricDirection::closer_to_ground_truth, "", "Diversity"},
      {"multimodality", MetricDirection::higher, "", "MultiModality"},
      // Physical plausibility (docs/protocol.md 3 and 4; evaluator/physical/physical_metrics.hpp computes them).
      // The paper tables' columns first: Collision, Contact (Table II), Collision_s (Table III).
      {"collision_object", MetricDirection::lower, "fraction", "Collision"},  // frames with a body point > 1 cm deep
      {"contact_ratio", MetricDirection::higher, "fraction", "Contact"},      // frames with the body within 5 cm
      {"collision_scene", MetricDirection::lower, "fraction", "Collision_s"},  // body points in occupied voxels
      {"contact_chois", MetricDirection::closer_to_ground_truth, "fraction", "C%"},
      {"contact_chois_precision", MetricDirection::higher, "fraction", "C_prec"},
      {"contact_chois_recall", MetricDirection::higher, "fraction", "C_rec"},
      {"contact_chois_f1", MetricDirection::higher, "fraction", "C_F1"},
      {"penetration_hand", MetricDirection::lower, "m", "P_hand"},
      {"penetration", MetricDirection::lower, "m", "P"},
      {"collision_omomo", MetricDirection::lower, "m", "Coll_OMOMO"},
      {"collision_omomo_frames", MetricDirection::lower, "fraction", "Coll_OMOMO%"},
      {"collision_object_depth", MetricDirection::lower, "m", "Coll depth"},
      {"collision_scene_frames", MetricDirection::lower, "fraction", "Collision_s%"},
      {"foot_sliding", MetricDirection::lower, "mm/frame", "FS"},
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

std::string direction_words(MetricDirection d) {
  switch (d) {
    case MetricDirection::lower: return "lower is better";
    case MetricDirection::higher: return "higher is better";
    case MetricDirection::closer_to_ground_truth: return "closer to ground truth is better";
  }
  return "";
}

std::string metrics_with_direction(MetricDirection d) {
  std::string out;
  for (const auto& m : metric_catalog())
    if (m.direction == d) out += (out.empty() ? "" : ", ") + m.name;
  return out;
}

}  // namespace unihm
