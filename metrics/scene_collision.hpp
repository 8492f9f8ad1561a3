#pragma once
// Body-scene collision against an occupancy grid (docs/protocol.md 4; no released metric exists, this is
// unihm-eval's definition): per frame the fraction of body points in occupied voxels, averaged over
// frames, and the fraction of frames with any point in an occupied voxel.
#include <cstdint>

#include <Eigen/Core>

#include "metrics/occupancy_grid.hpp"

namespace unihm {

using ScenePoints = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct SceneCollision {
  double point_fraction = 0;  // mean over frames of (occupied points / points)
  double frame_fraction = 0;  // frames with at least one occupied point / frames
};

// points frame-major: rows [f * points_per_frame, (f + 1) * points_per_frame) are frame f.
// Throws std::invalid_argument if the rows are not a multiple of points_per_frame.
SceneCollision collision_scene(const OccupancyGrid& grid, const Eigen::Ref<const ScenePoints>& points,
                               std::int64_t points_per_frame, VoxelRounding rounding = VoxelRounding::floor,
                               OutOfBounds out_of_bounds = OutOfBounds::free);

}  // namespace unihm
