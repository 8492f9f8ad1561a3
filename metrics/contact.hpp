#pragma once
// Human-object contact (docs/protocol.md 3): CHOIS hand contact against the object's vertices, UniHM's
// body contact ratio against the object's surface or point cloud, and per-sequence agreement with
// ground-truth contact labels.
//
// Points are frame-major: rows [f * points_per_frame, (f + 1) * points_per_frame) belong to frame f.
// Frames are independent, so results do not depend on the thread count.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "metrics/signed_distance.hpp"

namespace unihm {

using FrameFlags = std::vector<std::uint8_t>;  // one 0/1 per frame

// Frame f is in contact when some point of the frame lies closer than `threshold` (strict <, as
// CHOIS) to some target point. Exact (a uniform grid of cell size `threshold` prunes the search).
// CHOIS contact: points = the two hand points, targets = the object's mesh vertices, 0.05 m.
// UniHM contact against a point cloud: points = body points, targets = the cloud.
FrameFlags contact_frames_points(const Eigen::Ref<const Points3f>& points, std::int64_t points_per_frame,
                                 const Eigen::Ref<const Points3f>& targets, float threshold = 0.05f);

// UniHM contact against a surface: some body point within `threshold` (<=) of the mesh surface
// (SignedDistanceField::distance capped at the threshold).
FrameFlags contact_frames_surface(const SignedDistanceField& surface, const Eigen::Ref<const Points3f>& points,
                                  std::int64_t points_per_frame, float threshold = 0.05f);

// Fraction of frames in contact (CHOIS "C%" is this fraction, printed as is). 0 for no frames.
double contact_fraction(const FrameFlags& frames);

struct ContactAgreement {
  double precision = 0, recall = 0, f1 = 0, accuracy = 0;
};
// CHOIS per-sequence scores: precision TP/(TP+FP), recall TP/(TP+FN), F1 their harmonic mean; each 0
// when its denominator is 0. Throws std::invalid_argument on a length mismatch.
ContactAgreement contact_agreement(const FrameFlags& predicted, const FrameFlags& truth);

}  // namespace unihm
