// Mesh checks (metrics/mesh.hpp) and the procedural primitives (metrics/mesh_primitives.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "metrics/mesh.hpp"
#include "metrics/mesh_primitives.hpp"

using unihm::MeshError;
using unihm::TriangleMesh;

namespace {

// Signed volume by the divergence theorem: positive iff the closed mesh faces outward.
double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).cast<double>().transpose();
    const Eigen::Vector3d b = m.vertices.row(m.faces(f, 1)).cast<double>().transpose();
    const Eigen::Vector3d c = m.vertices.row(m.faces(f, 2)).cast<double>().transpose();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

TriangleMesh drop_faces(const TriangleMesh& m, Eigen::Index first, Eigen::Index count) {
  TriangleMesh out = m;
  out.faces.resize(m.faces.rows() - count, 3);
  out.faces << m.faces.topRows(first), m.faces.bottomRows(m.faces.rows() - first - count);
  return out;
}

}  // namespace

TEST_CASE("primitives are closed, outward and of the analytic volume", "[mesh]") {
  const TriangleMesh box = unihm::box_mesh(Eigen::Vector3f(1.0f, 0.6f, 0.4f), Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  CHECK(box.vertices.rows() == 8);
  CHECK(box.faces.rows() == 12);
  CHECK(unihm::check_mesh(box).closed());
  CHECK(signed_volume(box) == Approx(0.24).epsilon(1e-6));

  const TriangleMesh sphere = unihm::icosphere_mesh(0.5f, 5);
  CHECK(sphere.faces.rows() == 20480);
  CHECK(unihm::check_mesh(sphere).closed());
  // Inscribed polyhedron: a little less than 4/3 pi r^3.
  const double sphere_volume = 4.0 / 3.0 * M_PI * 0.125;
  CHECK(signed_volume(sphere) < sphere_volume);
  CHECK(signed_volume(sphere) > 0.998 * sphere_volume);

  const TriangleMesh torus = unihm::torus_mesh(0.3f, 0.1f, 128, 48);
  CHECK(unihm::check_mesh(torus).closed());
  // Inscribed polygons (48-gon tube, 128-gon ring) hold a little less than 2 pi^2 R r^2.
  const double torus_volume = 2 * M_PI * M_PI * 0.3 * 0.01;
  CHECK(signed_volume(torus) < torus_volume);
  CHECK(signed_volume(torus) > 0.995 * torus_volume);

  const TriangleMesh cyl = unihm::cylinder_mesh(0.2f, 0.5f, 256);
  CHECK(unihm::check_mesh(cyl).closed());
  CHECK(signed_volume(cyl) == Approx(M_PI * 0.04 * 1.0).epsilon(1e-3));

  const TriangleMesh capsule = unihm::capsule_mesh(0.2f, 0.3f, 128, 32);
  CHECK(unihm::check_mesh(capsule).closed());
  CHECK(signed_volume(capsule) == Approx(M_PI * 0.04 * 0.6 + 4.0 / 3.0 * M_PI * 0.008).epsilon(2e-3));
}

TEST_CASE("merge_meshes shifts indices; disjoint closed parts stay closed", "[mesh]") {
  const TriangleMesh a = unihm::box_mesh(Eigen::Vector3f::Constant(1.0f));
  const TriangleMesh b = unihm::box_mesh(Eigen::Vector3f::Constant(0.5f), Eigen::Vector3f(3, 0, 0));
  const TriangleMesh m = unihm::merge_meshes({a, b});
  REQUIRE(m.vertices.rows() == 16);
  REQUIRE(m.faces.rows() == 24);
  CHECK(m.faces.row(12) == (b.faces.row(0).array() + 8).matrix());
  CHECK(m.vertices.row(8) == b.vertices.row(0));
  CHECK(unihm::check_mesh(m).closed());
  CHECK(signed_volume(m) == Approx(1.125).epsilon(1e-6));
}

TEST_CASE("check_mesh counts boundary and misoriented edges", "[mesh]") {
  const TriangleMesh box = unihm::box_mesh(Eigen::Vector3f::Constant(1.0f));
  SECTION("one square side removed: its 4 rim edges are boundary") {
    const auto topo = unihm::check_mesh(drop_faces(box, 0, 2));
    CHECK(topo.boundary_edges == 4);
    CHECK(topo.misoriented_edges == 0);
    CHECK_FALSE(topo.closed());
  }
  SECTION("one flipped triangle: its 3 edges are walked the same way twice") {
    TriangleMesh m = box;
    std::swap(m.faces(5, 1), m.faces(5, 2));
    const auto topo = unihm::check_mesh(m);
    CHECK(topo.boundary_edges == 0);
    CHECK(topo.misoriented_edges == 3);
    CHECK_FALSE(topo.closed());
  }
  SECTION("a zero-area face with distinct indices is accepted") {
    TriangleMesh m;
    m.vertices.resize(4, 3);
    m.vertices << 0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0;
    m.faces.resize(2, 3);
    m.faces << 0, 1, 2, 0, 1, 3;
    const auto topo = unihm::check_mesh(m);
    CHECK(topo.boundary_edges == 4);
    CHECK(topo.misoriented_edges == 1);  // both faces walk 0 -> 1
  }
}

TEST_CASE("check_mesh names what makes a mesh unusable", "[mesh]") {
  const TriangleMesh box = unihm::box_mesh(Eigen::Vector3f::Constant(1.0f));
  auto message = [](const TriangleMesh& m) {
    try {
      unihm::check_mesh(m);
    } catch (const MeshError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TriangleMesh m = box;
  m.vertices.resize(0, 3);
  CHECK_THAT(message(m), Catch::Contains("no vertices"));
  m = box;
  m.faces.resize(0, 3);
  CHECK_THAT(message(m), Catch::Contains("no faces"));
  m = box;
  m.vertices(3, 1) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THAT(message(m), Catch::Contains("vertex 3 is not finite"));
  m = box;
  m.faces(7, 2) = 8;
  CHECK_THAT(message(m), Catch::Contains("face 7") && Catch::Contains("out of range [0, 8)"));
  m = box;
  m.faces(4, 1) = -1;
  CHECK_THAT(message(m), Catch::Contains("face 4") && Catch::Contains("-1"));
  m = box;
  m.faces(2, 1) = m.faces(2, 0);
  CHECK_THAT(message(m), Catch::Contains("face 2 repeats a vertex"));
  // Three triangles on one edge (0, 1): a fin glued onto a sheet.
  TriangleMesh fin;
  fin.vertices.resize(5, 3);
  fin.vertices << 0, 0, 0, 1, 0, 0, 0.5f, 1, 0, 0.5f, -1, 0, 0.5f, 0, 1;
  fin.faces.resize(3, 3);
  fin.faces << 0, 1, 2, 1, 0, 3, 0, 1, 4;
  CHECK_THAT(message(fin), Catch::Contains("edge (0, 1) is shared by 3 faces") && Catch::Contains("non-manifold"));
}
