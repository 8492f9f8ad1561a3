// Farthest point sampling and ball query (see point_sampling.hpp).
#include "model/point_sampling.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace unihm {

namespace {
void require_xyz(const Eigen::Ref<const RowMatrixF>& p, const char* what) {
  if (p.cols() != 3)
    throw std::invalid_argument(std::string(what) + " must be (N, 3), got " + std::to_string(p.cols()) +
                                " columns");
}
}  // namespace

std::vector<int> farthest_point_sampling(const Eigen::Ref<const RowMatrixF>& points, int n) {
  require_xyz(points, "farthest_point_sampling: points");
  const Eigen::Index count = points.rows();
  if (n < 1 || n > count)
    throw std::invalid_argument("farthest_point_sampling: cannot choose " + std::to_string(n) + " of " +
                                std::to_string(count) + " points");
  // Serial on purpose: N is ~1e3, and the argmax must see indices in order for the tie rule.
  std::vector<double> nearest(static_cast<std::size_t>(count), std::numeric_limits<double>::infinity());
  std::vector<int> chosen(static_cast<std::size_t>(n));
  int last = 0;
  chosen[0] = 0;
  for (int s = 1; s < n; ++s) {
    double best = -1.0;
    int best_index = 0;
    for (Eigen::Index i = 0; i < count; ++i) {
      const double d = squared_distance(points, i, points, last);
      double& m = nearest[static_cast<std::size_t>(i)];
      if (d < m) m = d;
      if (m > best) best = m, best_index = static_cast<int>(i);  // strict: first index wins a tie
    }
    chosen[static_cast<std::size_t>(s)] = last = best_index;
  }
  return chosen;
}

RowMatrixI ball_query(const Eigen::Ref<const RowMatrixF>& points, const Eigen::Ref<const RowMatrixF>& centroids,
                      float radius, int nsample) {
  require_xyz(points, "ball_query: points");
  require_xyz(centroids, "ball_query: centroids");
  if (!(radius > 0.0f)) throw std::invalid_argument("ball_query: radius must be > 0");
  if (nsample < 1) throw std::invalid_argument("ball_query: nsample must be >= 1");
  const double r2 = static_cast<double>(radius) * static_cast<double>(radius);  // exact
  const Eigen::Index m = centroids.rows(), count = points.rows();
  RowMatrixI idx = RowMatrixI::Zero(m, nsample);
#pragma omp parallel for schedule(static)
  for (Eigen::Index c = 0; c < m; ++c) {
    int found = 0;
    for (Eigen::Index i = 0; i < count && found < nsample; ++i)
      if (squared_distance(points, i, centroids, c) < r2) idx(c, found++) = static_cast<int>(i);
    for (int k = found; k > 0 && k < nsample; ++k) idx(c, k) = idx(c, 0);  // pad with the first found
  }
  return idx;
}

}  // namespace unihm
