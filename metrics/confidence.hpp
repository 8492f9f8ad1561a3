#pragma once
// 95% confidence interval over replications (docs/protocol.md 1.6).
#include <vector>

namespace unihm {

struct ConfidenceInterval {
  double mean = 0;
  double ci95 = 0;  // 1.96 x population std (ddof = 0) / sqrt(n)
};

ConfidenceInterval confidence_interval(const std::vector<double>& values);

}  // namespace unihm
