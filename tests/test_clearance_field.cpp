// model/clearance_field: the signed floor-plan clearance against a brute force, and the push.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "model/clearance_field.hpp"

namespace {

using unihm::ClearanceField;
using unihm::VoxelGridView;

// A (nx, ny, nz) grid with columns [x0, x1) x [z0, z1) occupied from layer `from` up.
std::vector<std::uint8_t> room(int nx, int ny, int nz, int x0, int x1, int z0, int z1, int from) {
  std::vector<std::uint8_t> g(static_cast<std::size_t>(nx * ny * nz), 0);
  for (int x = x0; x < x1; ++x)
    for (int y = from; y < ny; ++y)
      for (int z = z0; z < z1; ++z) g[static_cast<std::size_t>((x * ny + y) * nz + z)] = 1;
  return g;
}

}  // namespace

TEST_CASE("clearance field: signed distances between cell centres, as a brute force", "[clearance]") {
  const int nx = 23, ny = 5, nz = 17;
  std::vector<std::uint8_t> g = room(nx, ny, nz, 4, 9, 6, 8, 2);
  g[static_cast<std::size_t>((19 * ny + 4) * nz + 2)] = 1;  // a lone voxel high up counts too
  g[static_cast<std::size_t>((15 * ny + 0) * nz + 14)] = 1;  // the floor layer (below 5 cm) does not
  const float voxel = 0.05f;
  const ClearanceField f = ClearanceField::from_grid(VoxelGridView{g.data(), nx, ny, nz}, {0, 0, 0}, voxel);
  REQUIRE(f.usable());
  auto occupied = [&](int x, int z) { return (x >= 4 && x < 9 && z >= 6 && z < 8) || (x == 19 && z == 2); };
  for (int x = 0; x < nx; ++x)
    for (int z = 0; z < nz; ++z) {
      double best = std::numeric_limits<double>::infinity();
      for (int a = 0; a < nx; ++a)
        for (int c = 0; c < nz; ++c)
          if (occupied(a, c) != occupied(x, z)) best = std::min(best, std::hypot(double(a - x), double(c - z)));
      const double want = (occupied(x, z) ? -best : best) * voxel;
      REQUIRE(f.value(x, z) == Approx(want).epsilon(1e-6));
    }
}

TEST_CASE("clearance field: bilinear value and gradient, and the push out to the margin", "[clearance]") {
  const std::vector<std::uint8_t> g = room(40, 3, 40, 18, 22, 0, 40, 0);  // a wall across z at x 0.9-1.1 m
  const ClearanceField f = ClearanceField::from_grid(VoxelGridView{g.data(), 40, 3, 40}, {0, -0.05f, 0}, 0.05f);
  float gx = 0, gz = 0;
  // x = 1.325 m is cell 26's centre: 5 cells (0.25 m) from cell 21's, the wall's last column
  REQUIRE(f.sample(1.325f, 1.0f, gx, gz) == Approx(0.25f).epsilon(1e-6));
  REQUIRE(gx == Approx(1.0f).epsilon(1e-5));
  REQUIRE(std::abs(gz) < 1e-5f);
  Eigen::MatrixX2f xz(3, 2), delta(3, 2);
  xz << 1.325f, 1.0f, 0.70f, 0.3f, 1.80f, 0.3f;
  unihm::clearance_push(f, 0.4f, xz, delta);
  CHECK(delta(0, 0) == Approx(0.15f).epsilon(1e-5));  // 0.25 -> 0.4 m, away from the wall
  CHECK(delta(1, 0) < -0.09f);                        // the other side moves the other way
  CHECK(delta(2, 0) == 0.0f);                         // 0.7 m away already
  CHECK(delta.col(1).cwiseAbs().maxCoeff() < 1e-5f);
  // no furniture, or nothing free: no field to push along
  const std::vector<std::uint8_t> empty(40 * 3 * 40, 0), full(40 * 3 * 40, 1);
  CHECK_FALSE(ClearanceField::from_grid(VoxelGridView{empty.data(), 40, 3, 40}, {0, 0, 0}, 0.05f).usable());
  CHECK_FALSE(ClearanceField::from_grid(VoxelGridView{full.data(), 40, 3, 40}, {0, 0, 0}, 0.05f).usable());
  CHECK_THROWS_AS(ClearanceField::from_grid(VoxelGridView{g.data(), 40, 3, 40}, {0, 0, 0}, 0.0f), std::invalid_argument);
}
