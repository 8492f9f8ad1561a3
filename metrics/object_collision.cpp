// OMOMO collision score and unihm-eval's object collision, from signed distances.
#include "metrics/object_collision.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace unihm {
namespace {

void check_finite(const ConstRowsF& d, const char* what) {
  if (!d.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite signed distance");
}

}  // namespace

OmomoCollision collision_omomo(const ConstRowsF& signed_distances, float depth) {
  check_finite(signed_distances, "collision_omomo");
  OmomoCollision out;
  const Eigen::Index frames = signed_distances.rows();
  if (frames == 0) return out;
  double score_sum = 0;
  std::int64_t counted_frames = 0;
  for (Eigen::Index f = 0; f < frames; ++f) {
    double frame_sum = 0;
    std::int64_t counted = 0;
    for (Eigen::Index k = 0; k < signed_distances.cols(); ++k) {
      const float d = signed_distances(f, k);
      if (d < 0 && -d > depth) {
        frame_sum -= d;
        ++counted;
      }
    }
    if (counted > 0) {
      score_sum += frame_sum / static_cast<double>(counted);  // the frame's mean, then over frames
      ++counted_frames;
    }
  }
  if (counted_frames > 0) out.score = score_sum / static_cast<double>(counted_frames);
  out.frame_fraction = static_cast<double>(counted_frames) / static_cast<double>(frames);
  return out;
}

ObjectCollision collision_object(const ConstRowsF& signed_distances, float tolerance) {
  check_finite(signed_distances, "collision_object");
  ObjectCollision out;
  const Eigen::Index frames = signed_distances.rows();
  if (frames == 0) return out;
  double depth_sum = 0;
  std::int64_t points = 0, hit_frames = 0;
  for (Eigen::Index f = 0; f < frames; ++f) {
    bool hit = false;
    for (Eigen::Index k = 0; k < signed_distances.cols(); ++k) {
      const float d = signed_distances(f, k);
      if (d < -tolerance) {
        depth_sum -= d;
        ++points;
        hit = true;
      }
    }
    hit_frames += hit;
  }
  out.frame_fraction = static_cast<double>(hit_frames) / static_cast<double>(frames);
  if (points > 0) out.depth = depth_sum / static_cast<double>(points);
  return out;
}

}  // namespace unihm
