#pragma once
// A boolean voxel occupancy grid (docs/protocol.md 4): y-up, array order [ix][iy][iz], cubic voxels.
#include <array>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

namespace unihm {

// How a point maps to a voxel index: floor((p - min) / voxel) (default, exact cell membership), or
// trunc as the TRUMANS/LINGO model code does; they differ only for points below the min corner.
enum class VoxelRounding { floor, trunc };
// What a point outside the grid counts as. Default free: a body outside the scanned room is not
// inside furniture; the TRUMANS/LINGO model code treats it as occupied (option).
enum class OutOfBounds { free, occupied };

struct OccupancyGrid {
  std::array<std::int64_t, 3> dims{0, 0, 0};  // (nx, ny, nz)
  Eigen::Vector3f min_corner = Eigen::Vector3f::Zero();
  float voxel_size = 0.02f;
  std::vector<std::uint8_t> data;  // nx * ny * nz, index (ix * ny + iy) * nz + iz, nonzero = occupied

  // Throws std::invalid_argument on non-positive dims or voxel size, or a data size mismatch.
  void validate() const;
  bool occupied_voxel(std::int64_t ix, std::int64_t iy, std::int64_t iz) const {
    return data[static_cast<std::size_t>((ix * dims[1] + iy) * dims[2] + iz)] != 0;
  }
  // Occupancy of the voxel holding point p under the given rounding and out-of-bounds policies.
  bool occupied(const Eigen::Vector3f& p, VoxelRounding rounding = VoxelRounding::floor,
                OutOfBounds oob = OutOfBounds::free) const;
  Eigen::Vector3f max_corner() const;
};

}  // namespace unihm
