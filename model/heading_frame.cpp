#include "model/heading_frame.hpp"

#include <cmath>

namespace unihm {

Eigen::Vector4f quaternion_from_rotvec(const Eigen::Vector3f& v) {
  const float angle = v.norm();
  const float half = 0.5f * angle;
  const float k = angle > 0 ? std::sin(half) / angle : 0.5f;
  return Eigen::Vector4f(std::cos(half), v.x() * k, v.y() * k, v.z() * k);
}

Eigen::Vector3f rotvec_from_quaternion(const Eigen::Vector4f& q_in) {
  const Eigen::Vector4f q = q_in[0] < 0 ? Eigen::Vector4f(-q_in) : q_in;  // the angle in [0, pi]
  const Eigen::Vector3f u = q.tail<3>();
  const float s = u.norm();
  const float k = s > 0 ? 2.0f * std::atan2(s, q[0]) / s : 2.0f;
  return u * k;
}

Eigen::Vector4f quaternion_product(const Eigen::Vector4f& a, const Eigen::Vector4f& b) {
  return Eigen::Vector4f(a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                         a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                         a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                         a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]);
}

float heading_of(const Eigen::Vector4f& q) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  return std::atan2(2.0f * (x * z + w * y), 1.0f - 2.0f * (x * x + y * y));
}

Eigen::Vector3f nearest_equivalent_rotvec(const Eigen::Vector3f& v, const Eigen::Vector3f& ref) {
  const float angle = v.norm();
  if (!(angle > 1e-6f)) return v;
  const Eigen::Vector3f turn = v * (6.2831853f / angle);  // one full turn along v's axis
  Eigen::Vector3f best = v;
  float best_d = (v - ref).squaredNorm();
  for (int k = -2; k <= 2; ++k) {
    if (k == 0) continue;
    const Eigen::Vector3f c = v + static_cast<float>(k) * turn;
    const float d = (c - ref).squaredNorm();
    if (d < best_d) best = c, best_d = d;
  }
  return best;
}

}  // namespace unihm
