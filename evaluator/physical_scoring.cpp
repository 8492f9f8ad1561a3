#include "evaluator/physical_scoring.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <memory>

#include "evaluator/metric_catalog.hpp"
#include "evaluator/random_streams.hpp"

namespace unihm {
namespace {

// The bootstrap's documented stream (random_streams.hpp consumers 1 and 2 are crops and captions).
constexpr auto kBootstrapConsumer = StreamConsumer::physical_bootstrap;

// The reference can label contact frames only for a set of the same motions' shape and objects.
bool same_layout(const MotionSet& a, const MotionSet& b) {
  if (a.num_motions != b.num_motions || a.lengths != b.lengths) return false;
  const auto ia = a.extras.find("object_name"), ib = b.extras.find("object_name");
  if (ia == a.extras.end() || ib == b.extras.end()) return false;
  return ia->second.to_strings() == ib->second.to_strings();
}

std::vector<double> bootstrap(const std::vector<double>& values, std::uint32_t seed, int replications) {
  const auto k = static_cast<std::uint64_t>(values.size());
  std::vector<double> out;
  for (int r = 0; r < replications; ++r) {
    double sum = 0;
    for (std::uint64_t i = 0; i < k; ++i) {
      const double u = static_cast<double>(stream_bits(seed, kBootstrapConsumer, r, 0, i, 0) >> 11) * 0x1p-53;
      sum += values[std::min<std::uint64_t>(k - 1, static_cast<std::uint64_t>(u * static_cast<double>(k)))];
    }
    out.push_back(sum / static_cast<double>(k));
  }
  return out;
}

}  // namespace

bool carries_physical_inputs(const MotionSet& set) {
  return set.extras.count("object_name") != 0 || set.extras.count("scene_name") != 0;
}

std::string published_physical_name(const std::string& name) {
  return name == "collision_object_frames" ? "collision_object" : name;
}

PhysicalRows compute_physical_rows(const MotionSet& gt, const std::vector<ModelInput>& models,
                                   const PhysicalOptions& options, std::int64_t max_generated) {
  PhysicalRows out;
  const MotionSet* reference = gt.extras.count("object_name") ? &gt : nullptr;
  out.rows.push_back(physical_metrics(gt, options, reference));
  for (const auto& m : models) {
    std::unique_ptr<MotionSet> limited;
    const MotionSet* set = m.motions;
    if (max_generated > 0 && set->num_motions > max_generated) {
      std::vector<std::int64_t> first(static_cast<std::size_t>(max_generated));
      for (std::int64_t i = 0; i < max_generated; ++i) first[i] = i;
      limited = std::make_unique<MotionSet>(set->subset(first));
      set = limited.get();
    }
    if (carries_physical_inputs(gt) && !carries_physical_inputs(*set))
      out.warnings.push_back(fmt::format("{}: names no object or scene: only foot sliding is computed for it", m.label));
    const bool labels = reference && same_layout(*set, gt);
    out.rows.push_back(physical_metrics(*set, options, labels ? reference : nullptr));
  }
  return out;
}

void append_physical_series(ScoreReport& report, const PhysicalRows& physical, std::uint32_t seed, int replications) {
  for (std::size_t k = 0; k < physical.rows.size() && k < report.rows.size(); ++k) {
    std::map<std::string, std::vector<double>> per_metric;  // published name -> values of the motions that have it
    for (const auto& motion : physical.rows[k].motions)
      for (const auto& [name, value] : motion.values) per_metric[published_physical_name(name)].push_back(value);
    for (const auto& info : metric_catalog()) {
      auto it = per_metric.find(info.name);
      if (it == per_metric.end() || it->second.empty()) continue;
      const std::vector<double> values = bootstrap(it->second, seed, replications);
      report.rows[k].metrics.push_back({info.name, values, confidence_interval(values)});
    }
  }
  report.warnings.insert(report.warnings.end(), physical.warnings.begin(), physical.warnings.end());
}

}  // namespace unihm
