#pragma once
// The two point-set operations of PointNet++ (Qi et al. 2017), deterministic:
//   farthest_point_sampling  starts at point 0; each step adds the point whose squared distance to
//                            the chosen set is largest (the first such index on a tie), as the
//                            reference CUDA op (furthest_point_sampling) does.
//   ball_query               for every centroid, the first `nsample` points IN INDEX ORDER with
//                            squared distance < radius^2, padded with the first point found (the
//                            reference CUDA op's rule); a centroid with no neighbour gets index 0.
// Squared distances are float32 coordinate differences squared and summed in double: the products
// are exact there, so the result cannot depend on FMA contraction and a numpy/torch twin doing the
// same arithmetic selects exactly the same indices. Results never depend on the thread count.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "model/layers.hpp"

namespace unihm {

using RowMatrixI = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// points (N, 3); 1 <= n <= N. Returns n indices, the first one 0 (distinct unless points repeat).
// Throws std::invalid_argument for a bad shape or n.
std::vector<int> farthest_point_sampling(const Eigen::Ref<const RowMatrixF>& points, int n);

// points (N, 3), centroids (M, 3), radius > 0, nsample >= 1. Returns (M, nsample) indices into points.
RowMatrixI ball_query(const Eigen::Ref<const RowMatrixF>& points, const Eigen::Ref<const RowMatrixF>& centroids,
                      float radius, int nsample);

// Squared distance between row i of a and row j of b (3 columns), in double (see above).
inline double squared_distance(const Eigen::Ref<const RowMatrixF>& a, Eigen::Index i,
                               const Eigen::Ref<const RowMatrixF>& b, Eigen::Index j) {
  const double dx = static_cast<double>(a(i, 0) - b(j, 0));
  const double dy = static_cast<double>(a(i, 1) - b(j, 1));
  const double dz = static_cast<double>(a(i, 2) - b(j, 2));
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace unihm
