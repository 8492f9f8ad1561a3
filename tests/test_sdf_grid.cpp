// The CHOIS-compatible SDF grid (metrics/sdf_grid.hpp): sampling, trilinear lookup, border clamping.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "metrics/mesh_primitives.hpp"
#include "metrics/sdf_grid.hpp"

using unihm::Points3f;
using unihm::SdfGrid;

namespace {

// A grid holding an affine function of the unit-cube coordinate u: trilinear interpolation must
// reproduce it exactly inside the cube, and clamp u to [-1, 1] outside.
double affine(const Eigen::Vector3d& u) { return 0.3 * u.x() - 0.7 * u.y() + 0.2 * u.z() + 0.05; }

SdfGrid affine_grid(int n, const Eigen::Vector3f& centre, float extent) {
  std::vector<float> v(static_cast<std::size_t>(n) * n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d u(-1 + 2.0 * i / (n - 1), -1 + 2.0 * j / (n - 1), -1 + 2.0 * k / (n - 1));
        v[(static_cast<std::size_t>(i) * n + j) * n + k] = static_cast<float>(affine(u));
      }
  return SdfGrid(std::move(v), n, centre, extent);
}

}  // namespace

TEST_CASE("trilinear lookup reproduces an affine grid and clamps at the border", "[sdf_grid]") {
  const Eigen::Vector3f centre(0.2f, 0.5f, -0.1f);
  const float extent = 0.8f;
  const SdfGrid grid = affine_grid(17, centre, extent);
  std::mt19937 gen(4);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);  // half the points outside the cube
  Points3f p(5000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    p.row(i) = centre.transpose() + 0.5f * extent * Eigen::RowVector3f(u(gen), u(gen), u(gen));
  Eigen::VectorXf out(p.rows());
  grid.lookup(p, out);
  int outside = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const Eigen::Vector3d unit = ((p.row(i).transpose() - centre) * (2.0f / extent)).cast<double>();
    outside += (unit.cwiseAbs().array() > 1).any();
    const double ref = affine(unit.cwiseMax(-1.0).cwiseMin(1.0)) * extent / 2;  // metres
    REQUIRE(std::abs(out[i] - ref) < 2e-6);
  }
  CHECK(outside > 2000);
}

TEST_CASE("array order is [ix][iy][iz] and grid nodes read back their values", "[sdf_grid]") {
  const int n = 4;
  std::vector<float> v(n * n * n, 0.0f);
  v[(1 * n + 2) * n + 3] = 1.0f;  // node ix=1, iy=2, iz=3
  const SdfGrid grid(v, n, Eigen::Vector3f::Zero(), 2.0f);  // unit cube == world, half extent 1
  Points3f p(3, 3);
  p << -1 + 2.0f / 3, -1 + 4.0f / 3, 1.0f,  // the node itself
      -1 + 4.0f / 3, -1 + 2.0f / 3, 1.0f,   // x and y swapped: another node, value 0
      -1 + 2.0f / 3, -1 + 4.0f / 3, 5.0f;   // z beyond the border: clamped back onto the node
  Eigen::VectorXf out(3);
  grid.lookup(p, out);
  CHECK(out[0] == Approx(1.0f).margin(1e-6));
  CHECK(out[1] == Approx(0.0f).margin(1e-6));
  CHECK(out[2] == Approx(1.0f).margin(1e-6));
}

TEST_CASE("a grid sampled from the exact field is within the interpolation bound", "[sdf_grid]") {
  const unihm::SignedDistanceField sphere(unihm::icosphere_mesh(0.4f, 4, Eigen::Vector3f(0.1f, 0.2f, 0.3f)));
  const int n = 40;
  const SdfGrid grid = SdfGrid::from_field(sphere, n);
  REQUIRE(grid.n() == n);
  CHECK(grid.max_extent() == Approx(0.8f).epsilon(1e-5));
  CHECK((grid.centre() - Eigen::Vector3f(0.1f, 0.2f, 0.3f)).norm() < 1e-5);
  // Nodes: the stored value times max_extent / 2 is the field's value there.
  const float half = grid.max_extent() / 2;
  Points3f node(1, 3);
  node << grid.centre().x() + half * (-1 + 2.0f * 5 / (n - 1)), grid.centre().y() + half * (-1 + 2.0f * 20 / (n - 1)),
      grid.centre().z() + half * (-1 + 2.0f * 33 / (n - 1));
  Eigen::VectorXf exact(1), looked(1);
  sphere.signed_distance(node, exact);
  grid.lookup(node, looked);
  CHECK(grid.values()[(5 * n + 20) * n + 33] * half == Approx(exact[0]).margin(1e-6));
  CHECK(looked[0] == Approx(exact[0]).margin(1e-6));
  // Between nodes a 1-Lipschitz function interpolates within one cell diagonal.
  std::mt19937 gen(2);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Points3f p(3000, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) = grid.centre().transpose() + half * Eigen::RowVector3f(u(gen), u(gen), u(gen));
  Eigen::VectorXf e(p.rows()), g(p.rows());
  sphere.signed_distance(p, e);
  grid.lookup(p, g);
  const float cell = grid.max_extent() / (n - 1);
  CHECK((e - g).cwiseAbs().maxCoeff() < std::sqrt(3.0f) * cell);
}

TEST_CASE("SdfGrid refuses inconsistent grids", "[sdf_grid]") {
  CHECK_THROWS_WITH(SdfGrid(std::vector<float>(26), 3, Eigen::Vector3f::Zero(), 1.0f), Catch::Contains("26 values for an n = 3 grid"));
  CHECK_THROWS_WITH(SdfGrid(std::vector<float>(8), 2, Eigen::Vector3f::Zero(), 0.0f), Catch::Contains("max_extent"));
  std::vector<float> nan(8, 0.0f);
  nan[5] = std::nanf("");
  CHECK_THROWS_WITH(SdfGrid(nan, 2, Eigen::Vector3f::Zero(), 1.0f), Catch::Contains("value 5 is not finite"));
}
