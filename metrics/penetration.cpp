// Mean positive penetration depth over frames x points.
#include "metrics/penetration.hpp"

#include <cmath>
#include <stdexcept>

namespace unihm {

double penetration(const ConstRowsF& signed_distances) {
  const Eigen::Index n = signed_distances.size();
  if (n == 0) return 0.0;
  double sum = 0;  // rows in order, float64: independent of threads
  for (Eigen::Index r = 0; r < signed_distances.rows(); ++r)
    for (Eigen::Index c = 0; c < signed_distances.cols(); ++c) {
      const float d = signed_distances(r, c);
      if (!std::isfinite(d))
        throw std::invalid_argument("penetration: non-finite signed distance at frame " + std::to_string(r) +
                                    ", point " + std::to_string(c));
      if (d < 0) sum -= d;
    }
  return sum / static_cast<double>(n);
}

}  // namespace unihm
