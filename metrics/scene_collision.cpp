// Fraction of body points in occupied voxels, per frame and over frames.
#include "metrics/scene_collision.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace unihm {

SceneCollision collision_scene(const OccupancyGrid& grid, const Eigen::Ref<const ScenePoints>& points,
                               std::int64_t points_per_frame, VoxelRounding rounding, OutOfBounds out_of_bounds) {
  grid.validate();
  if (points_per_frame <= 0 || points.rows() % points_per_frame != 0)
    throw std::invalid_argument("collision_scene: " + std::to_string(points.rows()) +
                                " points are not a whole number of frames of " + std::to_string(points_per_frame));
  const std::int64_t frames = points.rows() / points_per_frame;
  SceneCollision out;
  if (frames == 0) return out;
  std::vector<std::int64_t> hits(static_cast<std::size_t>(frames), 0);
#pragma omp parallel for schedule(dynamic)
  for (std::int64_t f = 0; f < frames; ++f) {
    std::int64_t n = 0;
    for (std::int64_t k = 0; k < points_per_frame; ++k)
      n += grid.occupied(points.row(f * points_per_frame + k).transpose(), rounding, out_of_bounds);
    hits[f] = n;
  }
  double fraction_sum = 0;  // summed in frame order: thread-count independent
  std::int64_t hit_frames = 0;
  for (auto n : hits) {
    fraction_sum += static_cast<double>(n) / static_cast<double>(points_per_frame);
    hit_frames += n > 0;
  }
  out.point_fraction = fraction_sum / static_cast<double>(frames);
  out.frame_fraction = static_cast<double>(hit_frames) / static_cast<double>(frames);
  return out;
}

}  // namespace unihm
