#include "model/hand_anchor.hpp"

#include <cmath>

namespace unihm {

namespace {

// Rodrigues: I + sin(a) K + (1 - cos(a)) K^2, K the cross-product matrix of the unit axis.
Eigen::Matrix3f rotation(const float* v) {
  const float a = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(a > 0.0f)) return Eigen::Matrix3f::Identity();
  const float x = v[0] / a, y = v[1] / a, z = v[2] / a;
  Eigen::Matrix3f k;
  k << 0.0f, -z, y, z, 0.0f, -x, -y, x, 0.0f;
  return Eigen::Matrix3f::Identity() + std::sin(a) * k + (1.0f - std::cos(a)) * (k * k);
}

// The world position of `joint` along its chain from the pelvis (SMPL parents).
Eigen::Vector3f chain_position(const int* chain, int n, const Eigen::Matrix3f& root_rot, const Eigen::Vector3f& pelvis,
                               const float* body_pose, const float* rest) {
  Eigen::Matrix3f g = root_rot;
  Eigen::Vector3f p = pelvis;
  int parent = 0;
  for (int i = 0; i < n; ++i) {
    const int j = chain[i];
    p += g * Eigen::Vector3f(rest[3 * j] - rest[3 * parent], rest[3 * j + 1] - rest[3 * parent + 1],
                             rest[3 * j + 2] - rest[3 * parent + 2]);
    if (body_pose != nullptr && i + 1 < n) g = g * rotation(body_pose + 3 * (j - 1));
    parent = j;
  }
  return p;
}

}  // namespace

Eigen::Vector3f wrist_midpoint(const Eigen::Vector3f& root_trans, const Eigen::Vector3f& root_orient,
                               const float* body_pose, const float* rest) {
  static const int left[] = {3, 6, 9, 13, 16, 18, 20};  // spine to the left wrist
  static const int right[] = {3, 6, 9, 14, 17, 19, 21};
  const Eigen::Matrix3f root_rot = rotation(root_orient.data());
  const Eigen::Vector3f pelvis = root_trans + Eigen::Vector3f(rest[0], rest[1], rest[2]);
  return 0.5f * (chain_position(left, 7, root_rot, pelvis, body_pose, rest) +
                 chain_position(right, 7, root_rot, pelvis, body_pose, rest));
}

}  // namespace unihm
