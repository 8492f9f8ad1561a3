// SMPL-style linear blend skinning on a hand-made 22-joint model with analytic answers.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // GCC 12 false positive in Eigen's AVX-512 code
#endif
#include <catch2/catch.hpp>

#include <omp.h>

#include <cmath>
#include <random>

#include "evaluator/physical/body_model.hpp"
#include "io/input_error.hpp"

using RowsF = unihm::BodyModel::RowsF;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A chain of 22 joints 0.1 m apart along +y; one vertex per joint, rigidly skinned to it, plus one
// vertex at (1, 0, 0) skinned to the root. Shape blend moves every vertex +x by beta_0 * 0.01.
// The regressor reads joint k from vertex k.
unihm::BodyModel chain_model(bool pose_blend = false) {
  const int j = 22, v = 23;
  RowsF vt = RowsF::Zero(v, 3), sd = RowsF::Zero(3 * v, 2), pd = RowsF::Zero(3 * v, 9 * (j - 1));
  RowsF jr = RowsF::Zero(j, v), w = RowsF::Zero(v, j);
  std::vector<std::int64_t> parents(j);
  for (int k = 0; k < j; ++k) {
    vt(k, 1) = 0.1f * k;
    jr(k, k) = 1;
    w(k, k) = 1;
    parents[k] = k - 1;
  }
  vt(22, 0) = 1;
  w(22, 0) = 1;
  for (int i = 0; i < v; ++i) sd(3 * i, 0) = 0.01f;
  if (pose_blend) pd(3 * 22 + 1, 0) = 1.0f;  // vertex 22 moves +y by (R_1 - I)(0, 0)
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> f(1, 3);
  f << 0, 1, 22;
  return unihm::BodyModel(vt, sd, pd, jr, w, parents, f);
}

RowsF zeros(int t, int c) { return RowsF::Zero(t, c); }

}  // namespace

TEST_CASE("zero pose returns the template plus translation and shape", "[body_model]") {
  const auto m = chain_model();
  RowsF trans(1, 3);
  trans << 0.5f, 0.2f, -1.0f;
  Eigen::VectorXf betas(1);
  betas << 2.0f;
  const auto out = m.forward(trans, zeros(1, 3), zeros(1, 63), betas);
  CHECK(out.vertices[22 * 3 + 0] == Approx(1.0 + 0.02 + 0.5));
  CHECK(out.vertices[5 * 3 + 1] == Approx(0.5 + 0.2));
  CHECK(out.joints[21 * 3 + 1] == Approx(2.1 + 0.2));
}

TEST_CASE("a root rotation turns the body about the root joint", "[body_model]") {
  const auto m = chain_model();
  RowsF orient(1, 3);
  orient << 0, 0, static_cast<float>(kPi / 2);  // 90 degrees about +z: +x -> +y, +y -> -x
  const auto out = m.forward(zeros(1, 3), orient, zeros(1, 63));
  CHECK(out.vertices[22 * 3 + 0] == Approx(0).margin(1e-6));
  CHECK(out.vertices[22 * 3 + 1] == Approx(1).margin(1e-6));
  CHECK(out.joints[10 * 3 + 0] == Approx(-1.0).margin(1e-6));
}

TEST_CASE("a joint rotation moves its descendants only; the pose blend uses R - I", "[body_model]") {
  const auto m = chain_model(true);
  RowsF pose = zeros(1, 63);
  pose(0, 3 * 4 + 0) = static_cast<float>(kPi / 2);  // joint 5 (body_pose row 4) 90 degrees about +x
  const auto out = m.forward(zeros(1, 3), zeros(1, 3), pose);
  CHECK(out.joints[4 * 3 + 1] == Approx(0.4));
  CHECK(out.joints[5 * 3 + 1] == Approx(0.5));
  // joint 6 was 0.1 above joint 5: +y -> +z after 90 degrees about x
  CHECK(out.joints[6 * 3 + 1] == Approx(0.5).margin(1e-6));
  CHECK(out.joints[6 * 3 + 2] == Approx(0.1).margin(1e-6));
  CHECK(out.vertices[22 * 3 + 1] == Approx(0).margin(1e-6));  // joint 1 unposed: (R_1 - I) = 0
  RowsF pose1 = zeros(1, 63);
  pose1(0, 1) = static_cast<float>(kPi / 3);  // joint 1 60 degrees about +y: R(0,0) - 1 = cos - 1
  const auto out1 = m.forward(zeros(1, 3), zeros(1, 3), pose1);
  CHECK(out1.vertices[22 * 3 + 1] == Approx(std::cos(kPi / 3) - 1).margin(1e-6));
}

TEST_CASE("LBS is identical whatever the thread count", "[body_model]") {
  const auto m = chain_model(true);
  std::mt19937 gen(5);
  std::normal_distribution<float> n(0, 0.5f);
  RowsF tr(16, 3), ro(16, 3), bp(16, 63);
  for (auto* a : {&tr, &ro, &bp})
    for (Eigen::Index i = 0; i < a->size(); ++i) a->data()[i] = n(gen);
  omp_set_num_threads(1);
  const auto one = m.forward(tr, ro, bp);
  omp_set_num_threads(2);
  const auto two = m.forward(tr, ro, bp);
  CHECK(one.vertices == two.vertices);
  CHECK(one.joints == two.joints);
}

TEST_CASE("body model errors name the file and key", "[body_model]") {
  CHECK_THROWS_AS(unihm::BodyModel::load("/nonexistent/SMPLX_NEUTRAL.npz"), unihm::InputError);
  const auto m = chain_model();
  CHECK_THROWS_AS(m.forward(zeros(2, 3), zeros(1, 3), zeros(2, 63)), std::invalid_argument);
  Eigen::VectorXf too_many(3);
  CHECK_THROWS_AS(m.forward(zeros(1, 3), zeros(1, 3), zeros(1, 63), too_many), std::invalid_argument);
  std::vector<std::int64_t> bad_parents(22, 0);
  bad_parents[3] = 7;  // a child before its parent
  CHECK_THROWS_WITH(unihm::BodyModel(RowsF::Zero(2, 3), RowsF::Zero(6, 1), RowsF::Zero(6, 189), RowsF::Zero(22, 2),
                                     RowsF::Zero(2, 22), bad_parents, {}),
                    Catch::Contains("kintree_table"));
}
