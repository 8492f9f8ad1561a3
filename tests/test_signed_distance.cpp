// Exact (signed) distance on Embree (metrics/signed_distance.hpp) against analytic answers.
#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

#include "metrics/face_candidates.hpp"
#include "metrics/mesh_primitives.hpp"
#include "metrics/point_triangle_distance.hpp"
#include "metrics/signed_distance.hpp"

using unihm::InsideTest;
using unihm::Points3f;
using unihm::SignedDistanceField;
using unihm::SignedDistanceOptions;
using unihm::TriangleMesh;

namespace {

const Eigen::Vector3f kHalf(0.5f, 0.3f, 0.2f);  // the test box's half sizes
const Eigen::Vector3f kCentre(0.1f, -0.2f, 0.05f);

// Exact signed distance to the axis-aligned box (negative inside), in double.
double box_sdf(const Eigen::Vector3f& p) {
  const Eigen::Vector3d q = ((p - kCentre).cast<double>().cwiseAbs() - kHalf.cast<double>());
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

Points3f uniform_points(int n, float lo, float hi, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  Points3f p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) << u(gen), u(gen), u(gen);
  return p;
}

Eigen::VectorXf signed_distance(const SignedDistanceField& f, const Points3f& p, SignedDistanceOptions o = {}) {
  Eigen::VectorXf out(p.rows());
  f.signed_distance(p, out, o);
  return out;
}

SignedDistanceField test_box() { return SignedDistanceField(unihm::box_mesh(2 * kHalf, kCentre)); }

std::string error_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("box: signed distance equals the analytic box SDF to 1e-6 m", "[sdf]") {
  const SignedDistanceField box = test_box();
  REQUIRE(box.is_closed());
  const Points3f p = uniform_points(20000, -1.0f, 1.0f, 7);
  const Eigen::VectorXf sd = signed_distance(box, p);
  Eigen::VectorXf d(p.rows());
  box.distance(p, d);
  double worst = 0;
  int inside = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double ref = box_sdf(p.row(i).transpose());
    worst = std::max(worst, std::abs(sd[i] - ref));
    inside += ref < 0;
    REQUIRE(d[i] == std::abs(sd[i]));  // same closest point, same float
  }
  CHECK(worst < 1e-6);
  CHECK(inside > 400);  // the box is 0.24 m^3 of the 8 m^3 cube: ~600 points inside
}

TEST_CASE("box: rays aimed exactly at vertices, edges and face diagonals are still signed right", "[sdf]") {
  const SignedDistanceField box = test_box();
  const TriangleMesh& mesh = box.mesh();
  std::vector<Eigen::Vector3f> targets;
  for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) targets.push_back(mesh.vertices.row(v).transpose());
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)  // every edge midpoint (box sides' diagonals included)
    for (int k = 0; k < 3; ++k)
      targets.push_back(0.5f * (mesh.vertices.row(mesh.faces(f, k)) + mesh.vertices.row(mesh.faces(f, (k + 1) % 3))).transpose());
  for (int rays : {1, 3, 5}) {
    const auto dirs = unihm::parity_ray_directions(rays);
    std::vector<Eigen::Vector3f> pts;
    for (const auto& t : targets)
      for (const auto& d : dirs)
        for (float s : {0.01f, 0.02f, 0.05f, 0.1f, 0.15f, 0.25f, -0.02f, -0.1f, -0.7f}) {
          // s > 0: the point sits behind the target, so the ray from it runs through the target.
          // With one ray only points inside are asked: from outside a ray can graze a corner,
          // which only the vote over several rays resolves.
          const Eigen::Vector3f p = t - s * d.cast<float>();
          if (rays == 1 && (s < 0 || box_sdf(p) > -1e-4)) continue;
          pts.push_back(p);
        }
    Points3f p(static_cast<Eigen::Index>(pts.size()), 3);
    for (std::size_t i = 0; i < pts.size(); ++i) p.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
    SignedDistanceOptions o;
    o.parity_rays = rays;
    const Eigen::VectorXf sd = signed_distance(box, p, o);
    int wrong = 0, checked = 0;
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      const double ref = box_sdf(p.row(i).transpose());
      if (std::abs(ref) < 1e-4) continue;  // on the surface: no sign to get right
      ++checked;
      wrong += (sd[i] < 0) != (ref < 0);
      CHECK(std::abs(sd[i] - ref) < 1e-6);
    }
    INFO("parity rays " << rays << ": " << checked << " points");
    CHECK(checked > (rays == 1 ? 50 : 300));
    CHECK(wrong == 0);
  }
}

TEST_CASE("fine icosphere: distance within the tessellation bound, signs exact", "[sdf]") {
  const float radius = 0.5f;
  const SignedDistanceField sphere(unihm::icosphere_mesh(radius, 5));
  // The polyhedron lies between the balls of radius r_min (nearest face plane) and R, so
  // |sd - (|p| - R)| <= R - r_min for every point.
  double r_min = radius;
  const auto& m = sphere.mesh();
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).cast<double>().transpose();
    const Eigen::Vector3d b = m.vertices.row(m.faces(f, 1)).cast<double>().transpose();
    const Eigen::Vector3d c = m.vertices.row(m.faces(f, 2)).cast<double>().transpose();
    r_min = std::min(r_min, std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  const double tol = radius - r_min + 1e-6;
  INFO("tessellation bound " << tol);
  CHECK(tol < 5e-4);
  const Points3f p = uniform_points(20000, -1.0f, 1.0f, 11);
  const Eigen::VectorXf sd = signed_distance(sphere, p);
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double ref = p.row(i).cast<double>().norm() - radius;
    REQUIRE(std::abs(sd[i] - ref) <= tol);
    if (std::abs(ref) > 2 * tol) REQUIRE((sd[i] < 0) == (ref < 0));
  }
}

TEST_CASE("torus: signs in the tube and the hole, distances within tessellation error", "[sdf]") {
  const double R = 0.3, r = 0.1;
  const SignedDistanceField torus(unihm::torus_mesh(0.3f, 0.1f, 256, 64));
  const Points3f p = uniform_points(20000, -0.5f, 0.5f, 3);
  const Eigen::VectorXf sd = signed_distance(torus, p);
  // Sagitta of the tube's 64-gon plus that of the 256-gon ring: the polyhedron's deviation.
  const double tol = r * (1 - std::cos(M_PI / 64)) + (R + r) * (1 - std::cos(M_PI / 256)) + 1e-6;
  int inside = 0, in_hole = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const Eigen::Vector3d q = p.row(i).cast<double>().transpose();
    const double ref = std::hypot(std::hypot(q.x(), q.z()) - R, q.y()) - r;
    REQUIRE(std::abs(sd[i] - ref) <= tol);
    if (std::abs(ref) > 2 * tol) REQUIRE((sd[i] < 0) == (ref < 0));
    inside += ref < -2 * tol;
    in_hole += std::hypot(q.x(), q.z()) < R - r - 0.01 && std::abs(q.y()) < 0.05;
  }
  CHECK(inside > 500);
  CHECK(in_hole > 100);  // the hole is outside: covered by the sign check above
}

TEST_CASE("a cap reports +-max_distance beyond it and the exact value below it", "[sdf]") {
  const SignedDistanceField torus(unihm::torus_mesh(0.3f, 0.1f, 96, 32));
  const Points3f p = uniform_points(5000, -0.6f, 0.6f, 5);
  const Eigen::VectorXf full = signed_distance(torus, p);
  SignedDistanceOptions capped;
  capped.max_distance = 0.05f;
  const Eigen::VectorXf c = signed_distance(torus, p, capped);
  Eigen::VectorXf d(p.rows());
  torus.distance(p, d, 0.05f);
  int beyond = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if (std::abs(full[i]) >= 0.05f) {
      ++beyond;
      REQUIRE(c[i] == std::copysign(0.05f, full[i]));
      REQUIRE(d[i] == 0.05f);
    } else {
      REQUIRE(c[i] == full[i]);
      REQUIRE(d[i] == std::abs(full[i]));
    }
  }
  CHECK(beyond > 1000);
  CHECK(beyond < 4900);
}

TEST_CASE("open meshes: parity refused with the reason, winding numbers sign them", "[sdf]") {
  TriangleMesh open = unihm::box_mesh(2 * kHalf, kCentre);
  open.faces = open.faces.topRows(10).eval();  // drop the +z side (the last two triangles)
  const SignedDistanceField field(open);
  CHECK_FALSE(field.is_closed());
  CHECK(field.topology().boundary_edges == 4);
  const Points3f p = uniform_points(2000, -1.0f, 1.0f, 9);
  Eigen::VectorXf out(p.rows());
  const std::string msg = error_of([&] { field.signed_distance(p, out); });
  CHECK_THAT(msg, Catch::Contains("mesh is open") && Catch::Contains("4 boundary edges") && Catch::Contains("winding"));
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> in(p.rows());
  CHECK_THROWS_AS(field.inside(p, in), unihm::MeshError);
  field.distance(p, out);  // unsigned distance needs no sign: fine on open meshes

  SignedDistanceOptions w;
  w.inside_test = InsideTest::WindingNumber;
  field.signed_distance(p, out, w);
  int checked = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double ref = box_sdf(p.row(i).transpose());
    // Deep inside the box the missing lid subtends < 1/2 of the sphere; far outside ~0.
    const Eigen::Vector3f q = p.row(i).transpose() - kCentre;
    if (ref < -0.05 && q.z() < 0.0f) {
      REQUIRE(out[i] < 0);
      ++checked;
    }
    if (ref > 0.3) {
      REQUIRE(out[i] > 0);
      ++checked;
    }
  }
  CHECK(checked > 1000);
}

TEST_CASE("winding numbers agree with ray parity on closed meshes; orientation does not matter", "[sdf]") {
  TriangleMesh mesh = unihm::torus_mesh(0.3f, 0.1f, 64, 24);
  const Points3f p = uniform_points(3000, -0.5f, 0.5f, 13);
  for (bool flip : {false, true}) {
    if (flip) mesh.faces.col(1).swap(mesh.faces.col(2));  // every face inward: still closed
    const SignedDistanceField field(mesh);
    REQUIRE(field.is_closed());
    SignedDistanceOptions w;
    w.inside_test = InsideTest::WindingNumber;
    const Eigen::VectorXf a = signed_distance(field, p), b = signed_distance(field, p, w);
    Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> in(p.rows());
    field.inside(p, in);
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      if (std::abs(a[i]) > 1e-4) REQUIRE(a[i] == b[i]);
      REQUIRE(static_cast<bool>(in[i]) == (a[i] < 0));
    }
  }
}

TEST_CASE("disjoint parts merged: inside either part is inside", "[sdf]") {
  const SignedDistanceField two(unihm::merge_meshes({unihm::box_mesh(Eigen::Vector3f::Constant(0.4f)),
                                                      unihm::icosphere_mesh(0.2f, 3, Eigen::Vector3f(1, 0, 0))}));
  Points3f p(4, 3);
  p << 0, 0, 0, 1, 0, 0, 0.5f, 0, 0, 1, 0.19f, 0;
  const Eigen::VectorXf sd = signed_distance(two, p);
  CHECK(sd[0] == Approx(-0.2f).margin(1e-6));
  CHECK(sd[1] < -0.19f);
  CHECK(sd[2] == Approx(0.3f).margin(1e-6));
  CHECK(sd[3] < 0);
}

TEST_CASE("signed distance is bitwise identical on 1 and 2 threads", "[sdf]") {
  const SignedDistanceField torus(unihm::torus_mesh(0.3f, 0.1f, 128, 48));
  const Points3f p = uniform_points(30000, -0.5f, 0.5f, 17);
  const int saved = omp_get_max_threads();
  Eigen::VectorXf s[2], d[2], c[2], w[2];
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> in[2];
  SignedDistanceOptions cap, wind;
  cap.max_distance = 0.05f;
  wind.inside_test = InsideTest::WindingNumber;
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    s[t] = signed_distance(torus, p);
    c[t] = signed_distance(torus, p, cap);
    w[t] = signed_distance(torus, p.topRows(2000), wind);
    d[t].resize(p.rows());
    torus.distance(p, d[t]);
    in[t].resize(p.rows());
    torus.inside(p, in[t]);
  }
  omp_set_num_threads(saved);
  CHECK(std::memcmp(s[0].data(), s[1].data(), sizeof(float) * s[0].size()) == 0);
  CHECK(std::memcmp(c[0].data(), c[1].data(), sizeof(float) * c[0].size()) == 0);
  CHECK(std::memcmp(w[0].data(), w[1].data(), sizeof(float) * w[0].size()) == 0);
  CHECK(std::memcmp(d[0].data(), d[1].data(), sizeof(float) * d[0].size()) == 0);
  CHECK(in[0] == in[1]);
}

TEST_CASE("bad queries are refused with the reason", "[sdf]") {
  const SignedDistanceField box = test_box();
  Points3f p = uniform_points(10, -1, 1, 1);
  p(6, 2) = std::numeric_limits<float>::infinity();
  Eigen::VectorXf out(p.rows());
  CHECK_THAT(error_of([&] { box.signed_distance(p, out); }), Catch::Contains("query point 6 is not finite"));
  p(6, 2) = 0;
  SignedDistanceOptions even;
  even.parity_rays = 2;
  CHECK_THAT(error_of([&] { box.signed_distance(p, out, even); }), Catch::Contains("parity_rays must be odd"));
  SignedDistanceOptions zero;
  zero.max_distance = 0;
  CHECK_THAT(error_of([&] { box.signed_distance(p, out, zero); }), Catch::Contains("max_distance must be > 0"));
  Eigen::VectorXf short_out(3);
  CHECK_THAT(error_of([&] { box.distance(p, short_out); }), Catch::Contains("3 entries for 10 points"));
  TriangleMesh bad = unihm::box_mesh(Eigen::Vector3f::Constant(1));
  bad.faces(0, 0) = 99;
  CHECK_THROWS_AS(SignedDistanceField(bad), unihm::MeshError);
}

// ---- The cell path (metrics/face_candidates.hpp): candidate lists, cached centre signs ----

namespace {

// Independent point-triangle distance (not Ericson's walk): the plane distance when the projection
// falls inside (all three edge normals agree), else the nearest of the three clamped segments.
double reference_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c) {
  auto seg = [&](const Eigen::Vector3d& s, const Eigen::Vector3d& e) {
    const Eigen::Vector3d se = e - s;
    const double t = se.squaredNorm() > 0 ? std::clamp(se.dot(p - s) / se.squaredNorm(), 0.0, 1.0) : 0.0;
    return (p - s - t * se).norm();
  };
  const double edges = std::min({seg(a, b), seg(b, c), seg(c, a)});
  const Eigen::Vector3d n = (b - a).cross(c - a);
  if (n.squaredNorm() == 0) return edges;
  const Eigen::Vector3d q = p - n * (n.dot(p - a) / n.squaredNorm());  // projection on the plane
  const bool in = n.dot((b - a).cross(q - a)) >= 0 && n.dot((c - b).cross(q - b)) >= 0 && n.dot((a - c).cross(q - c)) >= 0;
  return in ? std::min(edges, (p - q).norm()) : edges;
}

double brute_force_distance(const TriangleMesh& m, const Eigen::Vector3f& p) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    best = std::min(best, reference_triangle_distance(p.cast<double>(), m.vertices.row(m.faces(f, 0)).cast<double>().transpose(),
                                                      m.vertices.row(m.faces(f, 1)).cast<double>().transpose(),
                                                      m.vertices.row(m.faces(f, 2)).cast<double>().transpose()));
  return best;
}

// Points on the surface (random face, random barycentrics) pushed off by +-offset along a random
// direction: the near-surface points whose sign the cell centre cannot give.
Points3f near_surface_points(const TriangleMesh& m, int n, float offset, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_int_distribution<Eigen::Index> face(0, m.faces.rows() - 1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f), s(-1.0f, 1.0f);
  Points3f p(n, 3);
  for (int i = 0; i < n; ++i) {
    const Eigen::Index f = face(gen);
    float x = u(gen), y = u(gen);
    if (x + y > 1) x = 1 - x, y = 1 - y;
    const Eigen::Vector3f a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    const Eigen::Vector3f dir = Eigen::Vector3f(s(gen), s(gen), s(gen)).normalized();
    p.row(i) = (a + x * (b - a) + y * (c - a) + offset * s(gen) * dir).transpose();
  }
  return p;
}

Points3f stack(const Points3f& a, const Points3f& b) {
  Points3f out(a.rows() + b.rows(), 3);
  out << a, b;
  return out;
}

// The signed distances computed on `threads` OpenMP threads (the setting restored after).
Eigen::VectorXf signed_distance_on(int threads, const SignedDistanceField& f, const Points3f& p) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  Eigen::VectorXf out = signed_distance(f, p);
  omp_set_num_threads(saved);
  return out;
}

// Distances against the brute force over every face, signs against the per-point ray parity of
// inside() (which never uses the cell signs).
void check_against_brute_force(const SignedDistanceField& field, const Points3f& p, double tol) {
  const Eigen::VectorXf sd = signed_distance(field, p);
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> in(p.rows());
  field.inside(p, in);
  double worst = 0;
  int inside = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double ref = brute_force_distance(field.mesh(), p.row(i).transpose());
    worst = std::max(worst, std::abs(std::abs(sd[i]) - ref));
    if (sd[i] != 0) REQUIRE((sd[i] < 0) == static_cast<bool>(in[i]));
    inside += in[i];
  }
  INFO("worst |d| error " << worst << " m over " << p.rows() << " points, " << inside << " inside");
  CHECK(worst <= tol);
  CHECK(inside > p.rows() / 20);
}

}  // namespace

TEST_CASE("cells: torus distances equal the brute force, signs equal per-point ray parity", "[sdf][sdf_cells]") {
  const SignedDistanceField torus(unihm::torus_mesh(0.3f, 0.1f, 64, 24));
  // Uniform points (most far from the surface: the centre's sign) and near-surface ones (rays).
  const Points3f p = stack(uniform_points(3000, -0.6f, 0.6f, 21), near_surface_points(torus.mesh(), 2000, 0.01f, 22));
  check_against_brute_force(torus, p, 1e-6);
  const Points3f close = near_surface_points(torus.mesh(), 2000, 2e-4f, 23);  // within 0.2 mm
  check_against_brute_force(torus, close, 1e-6);
  // Within 5 um and 0.3 um: where float upper bounds lose most relative precision (their slack must hold).
  const Points3f touching = stack(near_surface_points(torus.mesh(), 20000, 5e-6f, 24), near_surface_points(torus.mesh(), 20000, 3e-7f, 25));
  const Eigen::VectorXf sd = signed_distance(torus, touching);
  double worst = 0;
  for (Eigen::Index i = 0; i < touching.rows(); ++i)
    worst = std::max(worst, std::abs(std::abs(sd[i]) - brute_force_distance(torus.mesh(), touching.row(i).transpose())));
  INFO("worst |d| error within 5 um of the surface: " << worst);
  CHECK(worst < 1e-7);
}

TEST_CASE("cells: box and icosphere against the brute force, far points outside the grid", "[sdf][sdf_cells]") {
  const SignedDistanceField box = test_box();
  check_against_brute_force(box, stack(uniform_points(3000, -1.0f, 1.0f, 31), near_surface_points(box.mesh(), 2000, 0.02f, 32)), 1e-6);
  const SignedDistanceField ball(unihm::icosphere_mesh(0.4f, 3, Eigen::Vector3f(0.2f, 0.1f, -0.3f)));
  check_against_brute_force(ball, stack(uniform_points(3000, -0.5f, 0.9f, 33), near_surface_points(ball.mesh(), 2000, 0.005f, 34)), 1e-6);
  // 3 to 5 m away: beyond the query grid (the box grown by half its size), the per-point path.
  Points3f far = uniform_points(500, 3.0f, 5.0f, 35);
  const Eigen::VectorXf sd = signed_distance(box, far);
  for (Eigen::Index i = 0; i < far.rows(); ++i) REQUIRE(std::abs(sd[i] - brute_force_distance(box.mesh(), far.row(i).transpose())) < 1e-6);
  SignedDistanceOptions capped;
  capped.max_distance = 0.05f;
  const Eigen::VectorXf c = signed_distance(box, far, capped);
  CHECK((c.array() == 0.05f).all());
}

TEST_CASE("cells: a flat box (one cell thick) and an open mesh's unsigned distance", "[sdf][sdf_cells]") {
  const SignedDistanceField slab(unihm::box_mesh(Eigen::Vector3f(1.0f, 0.002f, 0.6f)));
  check_against_brute_force(slab, stack(uniform_points(2000, -0.7f, 0.7f, 41), near_surface_points(slab.mesh(), 1000, 0.003f, 42)), 1e-6);
  TriangleMesh open = unihm::torus_mesh(0.3f, 0.1f, 48, 16);
  open.faces = open.faces.topRows(open.faces.rows() - 40).eval();
  const SignedDistanceField field(open);
  REQUIRE_FALSE(field.is_closed());
  const Points3f p = uniform_points(2000, -0.5f, 0.5f, 43);
  Eigen::VectorXf d(p.rows());
  field.distance(p, d);
  double worst = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) worst = std::max(worst, std::abs(d[i] - brute_force_distance(open, p.row(i).transpose())));
  CHECK(worst < 1e-6);
  Eigen::VectorXf out(p.rows());
  CHECK_THROWS_AS(field.signed_distance(p, out), unihm::MeshError);  // still refused without winding numbers
}

TEST_CASE("cells: cap_outside_only gives exact depth inside and min(d, cap) outside, on 1 and 2 threads", "[sdf][sdf_cells]") {
  const SignedDistanceField torus(unihm::torus_mesh(0.3f, 0.1f, 96, 32));
  const Points3f p = stack(uniform_points(20000, -0.6f, 0.6f, 51), near_surface_points(torus.mesh(), 5000, 0.06f, 52));
  const Eigen::VectorXf full = signed_distance(torus, p);
  SignedDistanceOptions o;
  o.max_distance = 0.05f;
  o.cap_outside_only = true;
  const int saved = omp_get_max_threads();
  Eigen::VectorXf c[2];
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    c[t] = signed_distance(torus, p, o);
  }
  omp_set_num_threads(saved);
  CHECK(std::memcmp(c[0].data(), c[1].data(), sizeof(float) * c[0].size()) == 0);
  int deep = 0, capped = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if (full[i] < 0) {
      REQUIRE(c[0][i] == full[i]);
      deep += full[i] < -0.05f;
    } else {
      REQUIRE(c[0][i] == std::min(full[i], 0.05f));
      capped += full[i] > 0.05f;
    }
  }
  CHECK(deep > 100);
  CHECK(capped > 1000);
}

TEST_CASE("SIMD point-triangle offsets equal the scalar walk in every region", "[sdf][sdf_cells]") {
  std::mt19937 gen(61);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  unihm::TriangleLanes lanes;
  double ox[8], oy[8], oz[8];
  bool degenerate[8];
  double worst = 0, worst_ref = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    std::vector<Eigen::Vector3d> a(8), b(8), c(8);
    for (int j = 0; j < 8; ++j) {
      a[j] = {u(gen), u(gen), u(gen)}, b[j] = {u(gen), u(gen), u(gen)}, c[j] = {u(gen), u(gen), u(gen)};
      if (j == 7) c[j] = a[j] + 1e-3 * (c[j] - a[j]);  // a sliver too
      lanes.ax[j] = a[j].x(), lanes.ay[j] = a[j].y(), lanes.az[j] = a[j].z(), lanes.bx[j] = b[j].x(), lanes.by[j] = b[j].y();
      lanes.bz[j] = b[j].z(), lanes.cx[j] = c[j].x(), lanes.cy[j] = c[j].y(), lanes.cz[j] = c[j].z();
    }
    const Eigen::Vector3d p(2 * u(gen), 2 * u(gen), 2 * u(gen));
    unihm::point_triangle_offsets(p.x(), p.y(), p.z(), lanes, ox, oy, oz, degenerate);
    for (int j = 0; j < 8; ++j) {
      REQUIRE_FALSE(degenerate[j]);
      const Eigen::Vector3d ref = unihm::point_triangle_offset(p, a[j], b[j], c[j]);
      worst = std::max(worst, (Eigen::Vector3d(ox[j], oy[j], oz[j]) - ref).norm());
      worst_ref = std::max(worst_ref, std::abs(ref.norm() - reference_triangle_distance(p, a[j], b[j], c[j])));
    }
  }
  INFO("worst SIMD - scalar offset " << worst << ", worst scalar - reference distance " << worst_ref);
  CHECK(worst < 1e-12);
  CHECK(worst_ref < 1e-12);
}

TEST_CASE("zero-area faces are measured by their edges (the walk alone gets them wrong)", "[sdf][sdf_cells]") {
  // A collinear face: its third vertex is the midpoint of a dyadic edge (found by a random search).
  TriangleMesh m;
  m.vertices.resize(3, 3);
  m.vertices << -1, 0.671875f, 0.1875f, 0.234375f, -0.265625f, -0.921875f, -0.3828125f, 0.203125f, -0.3671875f;
  m.faces.resize(1, 3);
  m.faces << 0, 1, 2;  // (0 + 1) / 2 = 2 exactly: zero area
  unihm::TriangleSoup soup;
  soup.assign(m.vertices, m.faces);
  std::mt19937 gen(71);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(u(gen), u(gen), u(gen));
    const unsigned f = 0;
    double d2 = 0;
    soup.distances2(p, &f, 1, &d2);
    const double ref = reference_triangle_distance(p, m.vertices.row(0).cast<double>().transpose(), m.vertices.row(1).cast<double>().transpose(),
                                                   m.vertices.row(2).cast<double>().transpose());
    worst = std::max(worst, std::max(std::abs(std::sqrt(d2) - ref), std::abs(std::sqrt(soup.distance2(p, f)) - ref)));
  }
  CHECK(worst < 1e-12);
}

TEST_CASE("cells: crowded cells split into octants; same answers as the brute force, on 1 and 2 threads", "[sdf][sdf_cells]") {
  // 30,000 points in a 0.2 m cube across the tube: ~1,000 per query cell (1/12 of the torus' 0.8 m
  // span), so cells split into octants three levels deep (more than 200 points each).
  const SignedDistanceField torus(unihm::torus_mesh(0.3f, 0.1f, 32, 12));
  Points3f p = uniform_points(30000, -0.1f, 0.1f, 81);
  p.col(0).array() += 0.3f;
  const Eigen::VectorXf one = signed_distance_on(1, torus, p);
  CHECK(std::memcmp(one.data(), signed_distance_on(2, torus, p).data(), sizeof(float) * one.size()) == 0);
  check_against_brute_force(torus, p, 1e-6);
}

namespace {

// A chair in the bench's shape (seat and back boxes, legs and back posts as cylinders) with coarser
// cylinders: their sides and caps are slivers, so the mesh takes the box lists.
TriangleMesh sliver_chair(int segments) {
  std::vector<TriangleMesh> parts;
  for (float x : {-0.2f, 0.2f})
    for (float z : {-0.2f, 0.2f}) parts.push_back(unihm::cylinder_mesh(0.02f, 0.2125f, segments, Eigen::Vector3f(x, 0.2125f, z)));
  for (float x : {-0.2f, 0.2f}) parts.push_back(unihm::cylinder_mesh(0.015f, 0.25f, segments, Eigen::Vector3f(x, 0.725f, -0.215f)));
  parts.push_back(unihm::box_mesh(Eigen::Vector3f(0.46f, 0.05f, 0.46f), Eigen::Vector3f(0.0f, 0.45f, 0.0f)));
  parts.push_back(unihm::box_mesh(Eigen::Vector3f(0.36f, 0.3f, 0.03f), Eigen::Vector3f(0.0f, 0.8f, -0.215f)));
  return unihm::merge_meshes(parts);
}

bool any_thin(const TriangleMesh& m) {
  unihm::TriangleSoup soup;
  soup.assign(m.vertices, m.faces);
  return soup.any_thin();
}

}  // namespace

TEST_CASE("thin faces: slivers are flagged, regular tessellations are not", "[sdf][sdf_cells]") {
  CHECK(any_thin(sliver_chair(120)));
  CHECK_FALSE(any_thin(unihm::torus_mesh(0.3f, 0.1f, 64, 24)));
  CHECK_FALSE(any_thin(unihm::icosphere_mesh(0.4f, 3)));
  CHECK_FALSE(any_thin(unihm::box_mesh(Eigen::Vector3f(1.0f, 1.0f, 1.0f))));
  TriangleMesh one;
  one.vertices.resize(3, 3);
  one.vertices << 0, 0, 0, 1, 0, 0, 0.5f, 0.1f, 0;  // longest edge 1, height 0.1 on it: aspect 10 > 8
  one.faces.resize(1, 3);
  one.faces << 0, 1, 2;
  CHECK(any_thin(one));
  one.vertices(2, 1) = 0.2f;  // aspect 5
  CHECK_FALSE(any_thin(one));
}

TEST_CASE("cells, box lists: a chair of slivers against the brute force, on 1 and 2 threads, capped", "[sdf][sdf_cells]") {
  const SignedDistanceField chair(sliver_chair(120));
  REQUIRE(any_thin(chair.mesh()));
  // Points around it (most far: box lists of many faces), near the surface (1 cm, 0.2 mm: the box
  // bound against the exact test) and far outside the grid.
  Points3f around = uniform_points(3000, -0.4f, 1.1f, 91);
  const Points3f p = stack(stack(around, near_surface_points(chair.mesh(), 2500, 0.01f, 92)),
                           near_surface_points(chair.mesh(), 2500, 2e-4f, 93));
  check_against_brute_force(chair, p, 1e-6);
  const Eigen::VectorXf s[2] = {signed_distance_on(1, chair, p), signed_distance_on(2, chair, p)};
  CHECK(std::memcmp(s[0].data(), s[1].data(), sizeof(float) * s[0].size()) == 0);
  SignedDistanceOptions capped;
  capped.max_distance = 0.05f;
  const Eigen::VectorXf c = signed_distance(chair, p, capped);
  int limited = 0;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    REQUIRE(std::abs(c[i]) == std::min(std::abs(s[0][i]), 0.05f));
    if (std::abs(c[i]) < 0.05f) REQUIRE(c[i] == s[0][i]);
    limited += std::abs(s[0][i]) > 0.05f;
  }
  CHECK(limited > 1000);
}
