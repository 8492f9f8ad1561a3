// CHOIS hand contact, UniHM contact ratio and contact agreement on analytic cases.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC 12 false positive in Eigen's AVX-512 code
#endif
#include <catch2/catch.hpp>

#include <omp.h>

#include <random>
#include <stdexcept>

#include "metrics/contact.hpp"
#include "metrics/mesh_primitives.hpp"

using unihm::Points3f;

namespace {

Points3f rows(std::initializer_list<std::array<float, 3>> pts) {
  Points3f p(static_cast<Eigen::Index>(pts.size()), 3);
  Eigen::Index i = 0;
  for (const auto& q : pts) p.row(i++) << q[0], q[1], q[2];
  return p;
}

}  // namespace

TEST_CASE("CHOIS contact: a hand within 5 cm of the nearest vertex, strict", "[contact]") {
  const unihm::TriangleMesh box = unihm::box_mesh(Eigen::Vector3f(1, 1, 1));  // vertices at +-0.5
  // Frame 0: left hand 0.035 from corner (0.5, 0.5, 0.5) -> contact. Frame 1: 0.06 away -> none, although
  // it is 0.06 from the surface too. Frame 2: right hand touches a face centre 0.01 away, but the nearest
  // vertex is ~0.7 m away: point-to-vertex, so no contact. Frame 3: right hand 0.049 from a corner.
  const Points3f hands = rows({{0.535f, 0.5f, 0.5f}, {3, 3, 3},
                               {0.56f, 0.5f, 0.5f}, {3, 3, 3},
                               {3, 3, 3}, {0.51f, 0.0f, 0.0f},
                               {3, 3, 3}, {-0.5f, -0.549f, 0.5f}});
  const unihm::FrameFlags flags = unihm::contact_frames_points(hands, 2, box.vertices, 0.05f);
  CHECK(flags == unihm::FrameFlags{1, 0, 0, 1});
  CHECK(unihm::contact_fraction(flags) == 0.5);
  CHECK(unihm::contact_frames_points(hands, 2, box.vertices, 0.03f) == unihm::FrameFlags{0, 0, 0, 0});
}

TEST_CASE("UniHM contact ratio: body within 5 cm of the surface or a point cloud", "[contact]") {
  const unihm::SignedDistanceField sdf(unihm::box_mesh(Eigen::Vector3f(1, 1, 1)));
  // Frame 0: a point 0.03 outside the +x face; frame 1: 0.07 outside; frame 2: deep inside (0.4 from the
  // surface) -> not within 5 cm of the surface.
  const Points3f body = rows({{0.53f, 0, 0}, {2, 2, 2}, {0.57f, 0, 0}, {2, 2, 2}, {0.1f, 0, 0}, {2, 2, 2}});
  CHECK(unihm::contact_frames_surface(sdf, body, 2, 0.05f) == unihm::FrameFlags{1, 0, 0});
  const Points3f cloud = rows({{0.5f, 0, 0}, {0.1f, 0.03f, 0}});
  CHECK(unihm::contact_frames_points(body, 2, cloud, 0.05f) == unihm::FrameFlags{1, 0, 1});
}

TEST_CASE("contact agreement counts TP/FP/FN as CHOIS, 0 on empty denominators", "[contact]") {
  const unihm::FrameFlags pred{1, 1, 0, 0, 1}, truth{1, 0, 1, 0, 1};  // TP 2, FP 1, FN 1, TN 1
  const auto a = unihm::contact_agreement(pred, truth);
  CHECK(a.precision == Approx(2.0 / 3));
  CHECK(a.recall == Approx(2.0 / 3));
  CHECK(a.f1 == Approx(2.0 / 3));
  CHECK(a.accuracy == Approx(0.6));
  const auto none = unihm::contact_agreement({0, 0}, {0, 0});
  CHECK((none.precision == 0 && none.recall == 0 && none.f1 == 0 && none.accuracy == 1));
  CHECK_THROWS_AS(unihm::contact_agreement({0}, {0, 1}), std::invalid_argument);
}

TEST_CASE("contact flags do not depend on the thread count", "[contact]") {
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> u(-1, 1);
  Points3f targets(2000, 3), hands(4000, 3);
  for (Eigen::Index i = 0; i < targets.size(); ++i) targets.data()[i] = u(gen);
  for (Eigen::Index i = 0; i < hands.size(); ++i) hands.data()[i] = 1.2f * u(gen);
  omp_set_num_threads(1);
  const auto one = unihm::contact_frames_points(hands, 2, targets, 0.05f);
  omp_set_num_threads(2);
  const auto two = unihm::contact_frames_points(hands, 2, targets, 0.05f);
  CHECK(one == two);
  const double f = unihm::contact_fraction(one);
  CHECK((f > 0.05 && f < 0.95));
}

TEST_CASE("contact rejects points that are not whole frames", "[contact]") {
  const Points3f p = Points3f::Zero(3, 3);
  CHECK_THROWS_AS(unihm::contact_frames_points(p, 2, p, 0.05f), std::invalid_argument);
  CHECK_THROWS_AS(unihm::contact_frames_points(p, 3, p, 0.0f), std::invalid_argument);
}
