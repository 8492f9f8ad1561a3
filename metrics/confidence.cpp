#include "metrics/confidence.hpp"

#include <cmath>

namespace unihm {

ConfidenceInterval confidence_interval(const std::vector<double>& values) {
  ConfidenceInterval ci;
  if (values.empty()) return ci;
  const double n = static_cast<double>(values.size());
  double sum = 0;
  for (double v : values) sum += v;
  ci.mean = sum / n;
  double squares = 0;
  for (double v : values) squares += (v - ci.mean) * (v - ci.mean);
  ci.ci95 = 1.96 * std::sqrt(squares / n) / std::sqrt(n);  // population std, as np.std
  return ci;
}

}  // namespace unihm
