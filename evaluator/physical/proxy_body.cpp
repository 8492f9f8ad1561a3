// Capsule proxy body: deterministic surface points per bone, and proxy hand points.
#include "evaluator/physical/proxy_body.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>  // cross products

namespace unihm {
namespace {

constexpr int kJoints = 22;
constexpr double kGoldenAngle = 2.39996322972865332;  // pi (3 - sqrt 5)
constexpr double kPi = 3.14159265358979323846;

using Vec = Eigen::Vector3d;

Vec joint(const float* joints, std::int64_t f, int j) {
  const float* p = joints + (f * kJoints + j) * 3;
  return Vec(p[0], p[1], p[2]);
}

Vec unit_or(const Vec& v, const Vec& fallback) {
  const double n = v.norm();
  return n > 1e-9 ? Vec(v / n) : fallback;
}

// Two unit vectors orthogonal to u, built from the world axis least aligned with u.
void basis(const Vec& u, Vec& e1, Vec& e2) {
  const Vec a = std::abs(u.x()) < 0.6 ? Vec::UnitX() : (std::abs(u.y()) < 0.6 ? Vec::UnitY() : Vec::UnitZ());
  e1 = u.cross(a).normalized();
  e2 = u.cross(e1);
}

// n Fibonacci points on a sphere.
void sphere_points(const Vec& c, double r, int n, float* out) {
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / n, rho = std::sqrt(1.0 - z * z), phi = k * kGoldenAngle;
    const Vec p = c + r * Vec(rho * std::cos(phi), rho * std::sin(phi), z);
    for (int a = 0; a < 3; ++a) out[3 * k + a] = static_cast<float>(p[a]);
  }
}

// n points: 4 rings of n/8 on the cylinder, n/4 Fibonacci points on each hemispherical cap.
void capsule_points(const Vec& a, const Vec& b, double r, int n, float* out) {
  const Vec u = unit_or(b - a, Vec::UnitY());
  Vec e1, e2;
  basis(u, e1, e2);
  int k = 0;
  auto put = [&](const Vec& p) {
    for (int c = 0; c < 3; ++c) out[3 * k + c] = static_cast<float>(p[c]);
    ++k;
  };
  const int per_ring = n / 8, cap = n / 4;
  for (int ring = 0; ring < 4; ++ring)
    for (int i = 0; i < per_ring; ++i) {
      const double phi = 2 * kPi * (i + 0.5 * (ring % 2)) / per_ring;
      put(a + (b - a) * ((ring + 0.5) / 4.0) + r * (std::cos(phi) * e1 + std::sin(phi) * e2));
    }
  for (int end = 0; end < 2; ++end)
    for (int i = 0; i < cap; ++i) {
      const double z = (i + 0.5) / cap, rho = std::sqrt(1.0 - z * z), phi = i * kGoldenAngle;
      const Vec axis = end == 0 ? Vec(-u) : u;
      put((end == 0 ? a : b) + r * (z * axis + rho * (std::cos(phi) * e1 + std::sin(phi) * e2)));
    }
}

Vec hand_point(const float* joints, std::int64_t f, int side) {
  const int elbow = side == 0 ? 18 : 19, wrist = side == 0 ? 20 : 21;
  const Vec w = joint(joints, f, wrist);
  return w + kProxyHandOffset * unit_or(w - joint(joints, f, elbow), Vec::Zero());
}

Vec head_centre(const float* joints, std::int64_t f) {
  const Vec head = joint(joints, f, 15);
  return head + kProxyHeadOffset * unit_or(head - joint(joints, f, 12), Vec::UnitY());
}

void check_count(int n) {
  if (n <= 0 || n % 8 != 0)
    throw std::invalid_argument("proxy body: points per capsule must be a positive multiple of 8, got " +
                                std::to_string(n));
}

}  // namespace

const std::vector<ProxyBone>& proxy_bones() {
  static const std::vector<ProxyBone> bones = {
      {"pelvis_left_hip", 0, 1, 0.09f},   {"pelvis_right_hip", 0, 2, 0.09f}, {"lower_torso", 0, 3, 0.12f},
      {"mid_torso", 3, 6, 0.12f},         {"upper_torso", 6, 9, 0.12f},      {"neck", 9, 12, 0.06f},
      {"head_neck", 12, 15, 0.05f},       {"head", 15, 15, 0.10f},           {"left_thigh", 1, 4, 0.07f},
      {"right_thigh", 2, 5, 0.07f},       {"left_shin", 4, 7, 0.05f},        {"right_shin", 5, 8, 0.05f},
      {"left_foot", 7, 10, 0.04f},        {"right_foot", 8, 11, 0.04f},      {"left_collar", 9, 13, 0.06f},
      {"right_collar", 9, 14, 0.06f},     {"left_shoulder", 13, 16, 0.05f},  {"right_shoulder", 14, 17, 0.05f},
      {"left_upper_arm", 16, 18, 0.05f},  {"right_upper_arm", 17, 19, 0.05f}, {"left_forearm", 18, 20, 0.04f},
      {"right_forearm", 19, 21, 0.04f},   {"left_hand", 20, 20, kProxyHandRadius},
      {"right_hand", 21, 21, kProxyHandRadius},
  };
  return bones;
}

std::int64_t proxy_points_per_frame(int points_per_capsule) {
  check_count(points_per_capsule);
  return static_cast<std::int64_t>(proxy_bones().size()) * points_per_capsule;
}

std::vector<float> proxy_body_points(const float* joints, std::int64_t frames, int points_per_capsule) {
  const std::int64_t per_frame = proxy_points_per_frame(points_per_capsule);
  std::vector<float> out(static_cast<std::size_t>(frames * per_frame * 3));
  const auto& bones = proxy_bones();
#pragma omp parallel for schedule(dynamic)
  for (std::int64_t f = 0; f < frames; ++f)
    for (std::size_t b = 0; b < bones.size(); ++b) {
      float* dst = out.data() + (f * per_frame + static_cast<std::int64_t>(b) * points_per_capsule) * 3;
      const ProxyBone& bone = bones[b];
      if (bone.a != bone.b)
        capsule_points(joint(joints, f, bone.a), joint(joints, f, bone.b), bone.radius, points_per_capsule, dst);
      else if (bone.a == 15)
        sphere_points(head_centre(joints, f), bone.radius, points_per_capsule, dst);
      else
        sphere_points(hand_point(joints, f, bone.a == 20 ? 0 : 1), bone.radius, points_per_capsule, dst);
    }
  return out;
}

std::vector<float> proxy_hand_points(const float* joints, std::int64_t frames) {
  std::vector<float> out(static_cast<std::size_t>(frames * 6));
  for (std::int64_t f = 0; f < frames; ++f)
    for (int side = 0; side < 2; ++side) {
      const Vec p = hand_point(joints, f, side);
      for (int a = 0; a < 3; ++a) out[(f * 2 + side) * 3 + a] = static_cast<float>(p[a]);
    }
  return out;
}

std::vector<float> proxy_hand_surface_points(const float* joints, std::int64_t frames, int points_per_hand) {
  if (points_per_hand <= 0) throw std::invalid_argument("proxy hand surface: points_per_hand must be positive");
  std::vector<float> out(static_cast<std::size_t>(frames * 2 * points_per_hand * 3));
  for (std::int64_t f = 0; f < frames; ++f)
    for (int side = 0; side < 2; ++side)
      sphere_points(hand_point(joints, f, side), kProxyHandRadius, points_per_hand,
                    out.data() + (f * 2 + side) * points_per_hand * 3);
  return out;
}

}  // namespace unihm
