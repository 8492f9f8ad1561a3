#pragma once
// CHOIS penetration (docs/protocol.md 3): mean over all frames x points of max(0, -d), d the signed
// distance (negative inside) in metres. penetration_hand feeds it hand vertices, penetration all
// body points.
#include "metrics/matrix_types.hpp"

namespace unihm {

// signed_distances: (frames, points). Returns metres; 0 for an empty matrix. Throws
// std::invalid_argument on a non-finite entry.
double penetration(const ConstRowsF& signed_distances);

}  // namespace unihm
