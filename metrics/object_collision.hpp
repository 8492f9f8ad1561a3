#pragma once
// Body-object collision from signed distances (frames, points), negative inside, metres.
#include "metrics/matrix_types.hpp"

namespace unihm {

struct OmomoCollision {
  double score = 0;           // metres: mean over counted frames of the frame's mean counted depth
  double frame_fraction = 0;  // counted frames / frames
};
// OMOMO / CHOIS compute_collision: in each frame the points with d < 0 and |d| > depth count; a frame
// with any counted point is a counted frame and contributes the mean |d| of its counted points; the
// score is the mean of those per-frame means over counted frames (0 when none), as the public code
// averages (per frame first, then over counted frames).
OmomoCollision collision_omomo(const ConstRowsF& signed_distances, float depth = 0.04f);

struct ObjectCollision {
  double frame_fraction = 0;  // frames with some point deeper than the tolerance
  double depth = 0;           // metres: mean -d over all such points of all frames (0 when none)
};
// unihm-eval's object collision: a point collides when d < -tolerance.
ObjectCollision collision_object(const ConstRowsF& signed_distances, float tolerance = 0.01f);

}  // namespace unihm
