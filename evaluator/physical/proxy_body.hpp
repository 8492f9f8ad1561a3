#pragma once
// A capsule proxy body over the 22 SMPL joints, for motion sets that carry joints only.
// Each bone is a capsule of a documented radius (torso 0.12 m, ..., see proxy_bones()); the head is a
// sphere of 0.10 m around a point 0.08 m above the head joint along neck -> head. Surface points are
// a fixed deterministic pattern per capsule (rings x points per ring on the cylinder, plus
// hemisphere caps), so every frame has the same count and order.
// Hand points: CHOIS uses SMPL-X joints 28/43 (middle-finger bases), which 22 joints lack; the proxy
// hand point is the wrist pushed 0.09 m (about the wrist-to-knuckle length) along elbow -> wrist.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace unihm {

struct ProxyBone {
  const char* name;
  int a, b;      // joint indices; a == b is a sphere: the head (15) centred kProxyHeadOffset above the
                 // head joint along neck -> head, a hand (20/21) centred on the proxy hand point
  float radius;  // metres
};
const std::vector<ProxyBone>& proxy_bones();

constexpr float kProxyHeadOffset = 0.08f;  // metres above the head joint
constexpr float kProxyHandOffset = 0.09f;  // metres past the wrist along elbow -> wrist
constexpr float kProxyHandRadius = 0.05f;  // metres, the proxy hand sphere

// joints: T frames x 22 joints x 3 (row-major, T * 66 floats). Returns (T * P, 3) frame-major points
// of the whole proxy body; P = proxy_points_per_frame(points_per_capsule). points_per_capsule must
// be a positive multiple of 8 (half on 4 cylinder rings, a quarter on each cap); std::invalid_argument
// otherwise.
std::int64_t proxy_points_per_frame(int points_per_capsule = 64);
std::vector<float> proxy_body_points(const float* joints, std::int64_t frames, int points_per_capsule = 64);
// The two proxy hand points per frame (left, right): (T * 2, 3).
std::vector<float> proxy_hand_points(const float* joints, std::int64_t frames);
// Proxy hand surface: a sphere of kProxyHandRadius around each hand point, points_per_hand points per
// hand, (T * 2 * points_per_hand, 3) frame-major, left first.
std::vector<float> proxy_hand_surface_points(const float* joints, std::int64_t frames, int points_per_hand = 64);

}  // namespace unihm
