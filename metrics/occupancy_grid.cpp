// Voxel lookup with explicit rounding and out-of-bounds policies.
#include "metrics/occupancy_grid.hpp"

#include <cmath>
#include <string>

namespace unihm {

void OccupancyGrid::validate() const {
  for (int a = 0; a < 3; ++a)
    if (dims[a] <= 0) throw std::invalid_argument("OccupancyGrid: dimension " + std::to_string(a) + " is not positive");
  if (!(voxel_size > 0) || !std::isfinite(voxel_size))
    throw std::invalid_argument("OccupancyGrid: voxel size must be positive and finite");
  if (!min_corner.allFinite()) throw std::invalid_argument("OccupancyGrid: min corner is not finite");
  if (static_cast<std::int64_t>(data.size()) != dims[0] * dims[1] * dims[2])
    throw std::invalid_argument("OccupancyGrid: " + std::to_string(data.size()) + " cells for dims " +
                                std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                                std::to_string(dims[2]));
}

bool OccupancyGrid::occupied(const Eigen::Vector3f& p, VoxelRounding rounding, OutOfBounds oob) const {
  std::int64_t idx[3];
  for (int a = 0; a < 3; ++a) {
    const float u = (p[a] - min_corner[a]) / voxel_size;
    if (!std::isfinite(u)) return oob == OutOfBounds::occupied;
    const float r = rounding == VoxelRounding::floor ? std::floor(u) : std::trunc(u);
    if (r < 0 || r >= static_cast<float>(dims[a])) return oob == OutOfBounds::occupied;
    idx[a] = static_cast<std::int64_t>(r);
  }
  return occupied_voxel(idx[0], idx[1], idx[2]);
}

Eigen::Vector3f OccupancyGrid::max_corner() const {
  return min_corner + voxel_size * Eigen::Vector3f(static_cast<float>(dims[0]), static_cast<float>(dims[1]),
                                                   static_cast<float>(dims[2]));
}

}  // namespace unihm
