// Scene collision: a capsule proxy body in a voxel room; rounding and out-of-bounds policies; grid files.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC 12 false positive in Eigen's AVX-512 code
#endif
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "io/input_error.hpp"
#include "io/npy.hpp"
#include "evaluator/physical/proxy_body.hpp"
#include "io/scene_grid_io.hpp"
#include "metrics/scene_collision.hpp"

namespace fs = std::filesystem;
using unihm::OccupancyGrid;
using unihm::ScenePoints;

namespace {

// A 2 m x 2 m x 2 m room of 5 cm voxels from (-1, 0, -1), with a 10 cm thick occupied floor slab
// (y < 0.1) and a table block over x in [0.5, 1), y in [0.1, 0.8).
OccupancyGrid room() {
  OccupancyGrid g;
  g.dims = {40, 40, 40};
  g.min_corner = Eigen::Vector3f(-1, 0, -1);
  g.voxel_size = 0.05f;
  g.data.assign(40 * 40 * 40, 0);
  for (int x = 0; x < 40; ++x)
    for (int y = 0; y < 40; ++y)
      for (int z = 0; z < 40; ++z)
        if (y < 2 || (x >= 30 && y < 16)) g.data[(x * 40 + y) * 40 + z] = 1;
  return g;
}

// Standing T-pose-ish joints, feet at height `lift`, pelvis at x = `x`.
std::vector<float> standing(float x, float lift) {
  const float j[22][3] = {{0, 0.95f, 0},     {0.08f, 0.9f, 0},   {-0.08f, 0.9f, 0},  {0, 1.05f, 0},
                          {0.09f, 0.5f, 0},  {-0.09f, 0.5f, 0},  {0, 1.2f, 0},       {0.09f, 0.1f, 0},
                          {-0.09f, 0.1f, 0}, {0, 1.3f, 0},       {0.09f, 0.05f, 0.1f}, {-0.09f, 0.05f, 0.1f},
                          {0, 1.5f, 0},      {0.08f, 1.4f, 0},   {-0.08f, 1.4f, 0},  {0, 1.6f, 0},
                          {0.18f, 1.42f, 0}, {-0.18f, 1.42f, 0}, {0.45f, 1.42f, 0},  {-0.45f, 1.42f, 0},
                          {0.7f, 1.42f, 0},  {-0.7f, 1.42f, 0}};
  std::vector<float> out;
  for (const auto& p : j) {
    out.push_back(p[0] + x);
    out.push_back(p[1] + lift);
    out.push_back(p[2]);
  }
  return out;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("unihm_test_scene_" + std::to_string(::getpid())) / name;
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("a proxy body standing clear of the furniture collides with nothing", "[scene_collision]") {
  const OccupancyGrid g = room();
  const std::vector<float> joints = standing(-0.3f, 0.15f);  // feet lifted above the slab top (0.1 m)
  const std::vector<float> pts = unihm::proxy_body_points(joints.data(), 1);
  const Eigen::Map<const ScenePoints> p(pts.data(), static_cast<Eigen::Index>(pts.size() / 3), 3);
  CHECK(p.col(1).minCoeff() > 0.1f);
  const auto c = unihm::collision_scene(g, p, p.rows());
  CHECK(c.point_fraction == 0);
  CHECK(c.frame_fraction == 0);
}

TEST_CASE("a body walking into the table: the fraction equals the points inside the block", "[scene_collision]") {
  const OccupancyGrid g = room();
  std::vector<float> joints = standing(-0.3f, 0.15f);
  const std::vector<float> right = standing(0.5f, 0.15f);  // frame 1: the left arm side inside the table
  joints.insert(joints.end(), right.begin(), right.end());
  const std::vector<float> pts = unihm::proxy_body_points(joints.data(), 2);
  const std::int64_t per = unihm::proxy_points_per_frame();
  const Eigen::Map<const ScenePoints> p(pts.data(), 2 * per, 3);
  std::int64_t inside = 0;  // analytic membership of the table block, frame 1
  for (std::int64_t k = per; k < 2 * per; ++k) {
    const float x = p(k, 0), y = p(k, 1);
    const bool in_room = std::abs(p(k, 2)) < 1 && y < 2 && x < 1;
    inside += in_room && x >= 0.5f && y < 0.8f;
  }
  REQUIRE(inside > 0);
  const auto c = unihm::collision_scene(g, p, per);
  CHECK(c.frame_fraction == 0.5);
  CHECK(c.point_fraction == Approx(0.5 * static_cast<double>(inside) / static_cast<double>(per)));
  // Points past x = 1 leave the grid: counted only with the "occupied" out-of-bounds policy.
  const auto oob = unihm::collision_scene(g, p, per, unihm::VoxelRounding::floor, unihm::OutOfBounds::occupied);
  CHECK(oob.point_fraction > c.point_fraction);
}

TEST_CASE("floor and trunc differ just below the min corner", "[scene_collision]") {
  OccupancyGrid g = room();
  const Eigen::Vector3f below(-0.3f, -0.01f, 0.f);  // y 1 cm below the grid: trunc maps it into row 0
  CHECK_FALSE(g.occupied(below, unihm::VoxelRounding::floor, unihm::OutOfBounds::free));
  CHECK(g.occupied(below, unihm::VoxelRounding::trunc, unihm::OutOfBounds::free));
  CHECK(g.occupied(below, unihm::VoxelRounding::floor, unihm::OutOfBounds::occupied));
  CHECK(g.occupied(Eigen::Vector3f(0.7f, 0.5f, 0.2f)));
  CHECK_FALSE(g.occupied(Eigen::Vector3f(0.2f, 0.5f, 0.2f)));
}

TEST_CASE("grid files: known extents, sidecars and their errors", "[scene_collision]") {
  const fs::path dir = temp_dir("grids");
  std::vector<bool> cells(300 * 100 * 400, false);
  cells[(150 * 100 + 10) * 400 + 200] = true;  // voxel (150, 10, 200)
  std::unique_ptr<bool[]> raw(new bool[cells.size()]);
  for (std::size_t i = 0; i < cells.size(); ++i) raw[i] = cells[i];
  unihm::save_npy((dir / "trumans.npy").string(), unihm::NpyArray::from_bool({300, 100, 400}, raw.get()));
  const OccupancyGrid t = unihm::load_occupancy_grid((dir / "trumans.npy").string());
  CHECK(t.min_corner.isApprox(Eigen::Vector3f(-3, 0, -4)));
  CHECK(t.occupied(Eigen::Vector3f(0.01f, 0.21f, 0.01f)));  // (-3 + 150 * 0.02 + 0.01, ...)

  const bool small[8] = {0, 0, 0, 1, 0, 0, 0, 0};
  unihm::save_npy((dir / "small.npy").string(), unihm::NpyArray::from_bool({2, 2, 2}, small));
  CHECK_THROWS_AS(unihm::load_occupancy_grid((dir / "small.npy").string()), unihm::InputError);
  std::ofstream((dir / "small.json").string()) << R"({"min": [1, 2, 3], "voxel_size": 0.5})";
  const OccupancyGrid s = unihm::load_occupancy_grid((dir / "small.npy").string());
  CHECK(s.occupied(Eigen::Vector3f(1.2f, 2.7f, 3.7f)));  // voxel (0, 1, 1)
  std::ofstream((dir / "small.json").string()) << R"({"min": [1, 2, 3], "voxel_size": 0.5, "max": [2, 3, 9]})";
  CHECK_THROWS_WITH(unihm::load_occupancy_grid((dir / "small.npy").string()), Catch::Contains("does not match"));
  CHECK_THROWS_AS(unihm::load_occupancy_grid((dir / "absent.npy").string()), unihm::InputError);
  fs::remove_all(dir);
}
