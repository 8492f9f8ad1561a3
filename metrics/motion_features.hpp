#pragma once
// Weight-free motion features, so FID and diversity work with no learned evaluator. In the spirit
// of the kinetic (FID_k) and geometric (FID_g) features used for dance generation on AIST++; the
// exact definitions are documented in motion_features.cpp and README.
#include <string>
#include <vector>

#include "metrics/matrix_types.hpp"

namespace unihm {

enum class MotionFeatureKind { kinetic, geometric };

int motion_feature_dim(MotionFeatureKind kind);
std::string motion_feature_name(MotionFeatureKind kind);  // "kinetic" / "geometric"

// joints: `frames` x 22 x 3 contiguous global positions (metres, y-up) sampled at `fps`.
// Writes motion_feature_dim(kind) floats to out. Needs frames >= 3 (throws std::invalid_argument).
void motion_features(MotionFeatureKind kind, const float* joints, int frames, float fps, float* out);

}  // namespace unihm
