// Penetration and object collision: a box pushed into a box by known depths.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC 12 false positive in Eigen's AVX-512 code
#endif
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "metrics/mesh_primitives.hpp"
#include "metrics/object_collision.hpp"
#include "metrics/penetration.hpp"
#include "metrics/signed_distance.hpp"

using unihm::RowMatrixF;

namespace {

// Points of a small 5x5 face patch of a body box whose lower face sits `depth` below the top face
// (y = 0.5) of a unit object box, away from the object's edges: each point is `depth` inside.
unihm::Points3f pressed_patch(float depth) {
  unihm::Points3f p(25, 3);
  for (int i = 0; i < 25; ++i) p.row(i) << -0.1f + 0.05f * (i % 5), 0.5f - depth, -0.1f + 0.05f * (i / 5);
  return p;
}

}  // namespace

TEST_CASE("penetration of a box pushed 2 cm and 5 cm into a box", "[penetration]") {
  const unihm::SignedDistanceField sdf(unihm::box_mesh(Eigen::Vector3f(1, 1, 1)));
  RowMatrixF d(2, 50);
  for (int f = 0; f < 2; ++f) {
    unihm::Points3f pts(50, 3);
    pts.topRows(25) = pressed_patch(f == 0 ? 0.02f : 0.05f);
    pts.bottomRows(25) = pressed_patch(-0.1f);  // the same patch 10 cm above: outside
    Eigen::VectorXf out(50);
    sdf.signed_distance(pts, out);
    d.row(f) = out.transpose();
  }
  CHECK(d(0, 0) == Approx(-0.02f).margin(1e-6));
  // Half the points are inside, at 2 cm (frame 0) or 5 cm (frame 1): mean = (0.02 + 0.05) / 4.
  CHECK(unihm::penetration(d) == Approx((0.02 + 0.05) / 4).margin(1e-6));
  const auto omomo = unihm::collision_omomo(d, 0.04f);  // only frame 1 is deeper than 4 cm
  CHECK(omomo.frame_fraction == 0.5);
  CHECK(omomo.score == Approx(0.05).margin(1e-6));
  const auto obj = unihm::collision_object(d, 0.01f);  // both frames, 50 points at 2 or 5 cm
  CHECK(obj.frame_fraction == 1.0);
  CHECK(obj.depth == Approx(0.035).margin(1e-6));
}

TEST_CASE("OMOMO averages per frame first, then over counted frames", "[penetration]") {
  RowMatrixF d(3, 3);
  d << -0.05f, -0.07f, 0.2f,  // frame mean over counted 0.06
      -0.10f, -0.01f, -0.02f,  // counted: only 0.10
      -0.03f, 0.01f, 0.0f;     // none deeper than 4 cm
  const auto c = unihm::collision_omomo(d, 0.04f);
  CHECK(c.score == Approx((0.06 + 0.10) / 2).margin(1e-7));  // not the pooled (0.05+0.07+0.10)/3
  CHECK(c.frame_fraction == Approx(2.0 / 3));
  CHECK(unihm::penetration(d) == Approx((0.05 + 0.07 + 0.10 + 0.01 + 0.02 + 0.03) / 9).margin(1e-7));
  const auto o = unihm::collision_object(d, 0.04f);
  CHECK(o.frame_fraction == Approx(2.0 / 3));
  CHECK(o.depth == Approx((0.05 + 0.07 + 0.10) / 3).margin(1e-7));
}

TEST_CASE("no penetration, empty input and bad values", "[penetration]") {
  RowMatrixF d = RowMatrixF::Constant(4, 5, 0.3f);
  CHECK(unihm::penetration(d) == 0);
  CHECK(unihm::collision_omomo(d).score == 0);
  CHECK(unihm::collision_object(d).depth == 0);
  CHECK(unihm::penetration(RowMatrixF(0, 0)) == 0);
  d(1, 2) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(unihm::penetration(d), std::invalid_argument);
  CHECK_THROWS_AS(unihm::collision_omomo(d), std::invalid_argument);
}

#include "metrics/sdf_grid.hpp"

TEST_CASE("CHOIS grid: exact at the nodes, trilinear between, clamped at the border", "[penetration]") {
  const unihm::SignedDistanceField sdf(unihm::box_mesh(Eigen::Vector3f(1, 1, 1)));
  const unihm::SdfGrid grid = unihm::SdfGrid::from_field(sdf, 5);  // nodes at -0.5, -0.25, 0, 0.25, 0.5 per axis
  unihm::Points3f p(4, 3);
  p << 0, 0, 0,            // a node: -0.5
      0.25f, 0, 0,         // a node: -0.25
      0.125f, 0, 0,        // halfway: linear between -0.5 and -0.25
      3, 0, 0;             // far outside: clamped to the border node (0.5, 0, 0), distance 0
  Eigen::VectorXf d(4);
  grid.lookup(p, d);
  CHECK(d[0] == Approx(-0.5f).margin(1e-6));
  CHECK(d[1] == Approx(-0.25f).margin(1e-6));
  CHECK(d[2] == Approx(-0.375f).margin(1e-6));
  CHECK(d[3] == Approx(0.0f).margin(1e-6));
  CHECK_THROWS_AS(unihm::SdfGrid::from_field(sdf, 1), std::invalid_argument);
}
