// The heading-frame rotation helpers (model/heading_frame.hpp) against Eigen's own rotations (double),
// on random rotations: quaternion <-> rotation vector, the Hamilton product, the heading, and the
// continuous choice among equivalent rotation vectors. Sampler parity with the twin is
// tests/test_sampler_parity.py (heading_relative).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "model/heading_frame.hpp"

namespace {

Eigen::Matrix3d matrix_of(const Eigen::Vector3f& v) {
  const double angle = v.cast<double>().norm();
  if (angle == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v.cast<double>() / angle).toRotationMatrix();
}

Eigen::Matrix3d matrix_of(const Eigen::Vector4f& q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

}  // namespace

TEST_CASE("heading frame: rotation vectors, quaternions and products agree with Eigen", "[heading_frame]") {
  std::mt19937 gen(5);
  std::normal_distribution<float> normal(0.0f, 1.3f);
  // Float32 inputs and outputs: a few float ulps of angles up to about 2 pi.
  const double tol = 5e-6;
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector3f a(normal(gen), normal(gen), normal(gen)), b(normal(gen), normal(gen), normal(gen));
    const Eigen::Vector4f qa = unihm::quaternion_from_rotvec(a), qb = unihm::quaternion_from_rotvec(b);
    REQUIRE(std::abs(qa.norm() - 1.0f) < 1e-6f);
    REQUIRE((matrix_of(qa) - matrix_of(a)).cwiseAbs().maxCoeff() < tol);
    const Eigen::Vector3f back = unihm::rotvec_from_quaternion(qa);
    REQUIRE(back.norm() <= static_cast<float>(M_PI) + 1e-5f);  // the angle in [0, pi]
    REQUIRE((matrix_of(back) - matrix_of(a)).cwiseAbs().maxCoeff() < tol);
    const Eigen::Vector4f ab = unihm::quaternion_product(qa, qb);
    REQUIRE((matrix_of(ab) - matrix_of(a) * matrix_of(b)).cwiseAbs().maxCoeff() < tol);
    // heading: the yaw of the forward axis; float error grows as that axis nears vertical
    const Eigen::Vector3d f = matrix_of(a) * Eigen::Vector3d::UnitZ();
    const double horizontal = std::hypot(f.x(), f.z());
    const double d = std::remainder(unihm::heading_of(qa) - std::atan2(f.x(), f.z()), 2 * M_PI);
    REQUIRE(std::abs(d) * horizontal < 1e-6);
  }
  REQUIRE(unihm::rotvec_from_quaternion(Eigen::Vector4f(1, 0, 0, 0)).norm() == 0.0f);
  REQUIRE(unihm::quaternion_from_rotvec(Eigen::Vector3f::Zero()) == Eigen::Vector4f(1, 0, 0, 0));
}

TEST_CASE("heading frame: the equivalent rotation vector nearest the previous frame's", "[heading_frame]") {
  // A yaw of 3.1 rad followed by 3.2 rad: the canonical vector of the second is -3.083 about +y; the
  // continuous choice is +3.2, the same rotation.
  const Eigen::Vector3f prev(0.0f, 3.1f, 0.0f);
  const Eigen::Vector3f canonical = unihm::rotvec_from_quaternion(unihm::quaternion_from_rotvec(Eigen::Vector3f(0.0f, 3.2f, 0.0f)));
  REQUIRE(canonical.y() < 0);
  const Eigen::Vector3f chosen = unihm::nearest_equivalent_rotvec(canonical, prev);
  REQUIRE(std::abs(chosen.y() - 3.2f) < 1e-5f);
  REQUIRE((matrix_of(chosen) - matrix_of(canonical)).cwiseAbs().maxCoeff() < 1e-5);
  // Far from any turn the vector is kept; a zero vector stays zero.
  const Eigen::Vector3f small(0.1f, -0.2f, 0.05f);
  REQUIRE(unihm::nearest_equivalent_rotvec(small, Eigen::Vector3f(0.12f, -0.2f, 0.0f)) == small);
  REQUIRE(unihm::nearest_equivalent_rotvec(Eigen::Vector3f::Zero(), prev) == Eigen::Vector3f::Zero());
}
