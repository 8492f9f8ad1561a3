#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "model/point_sampling.hpp"

using unihm::ball_query;
using unihm::farthest_point_sampling;
using unihm::RowMatrixF;
using unihm::RowMatrixI;

namespace {

RowMatrixF random_cloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  RowMatrixF p(n, 3);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) p(i, c) = u(rng);
  return p;
}

RowMatrixF on_x_axis(const std::vector<float>& xs) {
  RowMatrixF p = RowMatrixF::Zero(static_cast<Eigen::Index>(xs.size()), 3);
  for (std::size_t i = 0; i < xs.size(); ++i) p(static_cast<Eigen::Index>(i), 0) = xs[i];
  return p;
}

double dist2(const RowMatrixF& p, int i, int j) { return (p.row(i) - p.row(j)).cast<double>().squaredNorm(); }

}  // namespace

TEST_CASE("farthest point sampling on a line, worked by hand", "[point_sampling]") {
  // Squared distances from x=0: 0 1 25 4 81 9 -> index 4 (x=9). Nearest to {0, 9}: 1 16 4 9 -> index 2
  // (x=5). Nearest to {0, 9, 5}: 1 4 4 (x=1, 2, 3) -> x=2 and x=3 tie; the first index (3) wins.
  const RowMatrixF p = on_x_axis({0, 1, 5, 2, 9, 3});
  const std::vector<int> idx = farthest_point_sampling(p, 4);
  CHECK(idx == std::vector<int>({0, 4, 2, 3}));
  // Ties: +1 and -1 are equally far from 0; the lower index is taken.
  CHECK(farthest_point_sampling(on_x_axis({0, 1, -1}), 2) == std::vector<int>({0, 1}));
  CHECK(farthest_point_sampling(on_x_axis({0, -1, 1}), 3) == std::vector<int>({0, 1, 2}));
}

TEST_CASE("farthest point sampling: every pick maximises the distance to the chosen set", "[point_sampling]") {
  const RowMatrixF p = random_cloud(700, 3);
  const std::vector<int> idx = farthest_point_sampling(p, 200);
  REQUIRE(idx.size() == 200);
  CHECK(idx[0] == 0);
  std::vector<int> sorted = idx;
  std::sort(sorted.begin(), sorted.end());
  CHECK(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());  // distinct
  // Brute force: the k-th pick's nearest distance to picks 0..k-1 is the largest over all points.
  for (int k = 1; k < 200; k += 13) {
    double best = -1.0;
    int best_i = -1;
    for (int i = 0; i < p.rows(); ++i) {
      double m = std::numeric_limits<double>::infinity();
      for (int j = 0; j < k; ++j) m = std::min(m, dist2(p, i, idx[static_cast<std::size_t>(j)]));
      if (m > best) best = m, best_i = i;
    }
    INFO("pick " << k);
    CHECK(idx[static_cast<std::size_t>(k)] == best_i);
  }
}

TEST_CASE("ball query keeps the first points in index order and pads with the first", "[point_sampling]") {
  // Binary-exact coordinates so the boundary case is exact: radius 0.25.
  const RowMatrixF p = on_x_axis({0.0f, 0.25f, 0.0625f, -0.125f, 0.5f, 0.1875f});
  const RowMatrixF c = on_x_axis({0.0f, 0.5f, 2.0f});
  const RowMatrixI idx = ball_query(p, c, 0.25f, 3);
  // centre 0: inside 0, 2, 3, 5 (x=0.25 is ON the sphere: not strictly inside) -> the first three.
  // centre 0.5: only 4 (x=0.25 on the sphere again) -> padded with 4. centre 2: nothing -> zeros.
  RowMatrixI expect(3, 3);
  expect << 0, 2, 3, 4, 4, 4, 0, 0, 0;
  CHECK(idx == expect);
}

TEST_CASE("ball query matches a brute-force scan on a random cloud", "[point_sampling]") {
  const RowMatrixF p = random_cloud(1024, 11);
  const std::vector<int> centre = farthest_point_sampling(p, 64);
  RowMatrixF c(64, 3);
  for (int m = 0; m < 64; ++m) c.row(m) = p.row(centre[static_cast<std::size_t>(m)]);
  const float radius = 0.2f;
  const RowMatrixI idx = ball_query(p, c, radius, 32);
  for (int m = 0; m < 64; ++m) {
    std::vector<int> inside;
    for (int i = 0; i < p.rows(); ++i)
      if ((p.row(i) - c.row(m)).cast<double>().squaredNorm() < double(radius) * radius) inside.push_back(i);
    REQUIRE(!inside.empty());
    for (int s = 0; s < 32; ++s) {
      const int want = s < static_cast<int>(inside.size()) ? inside[static_cast<std::size_t>(s)] : inside[0];
      CHECK(idx(m, s) == want);
    }
  }
}

TEST_CASE("point sampling is identical with 1 and 2 threads", "[point_sampling]") {
  const RowMatrixF p = random_cloud(2048, 5);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::vector<int> f1 = farthest_point_sampling(p, 512);
  RowMatrixF c(512, 3);
  for (int m = 0; m < 512; ++m) c.row(m) = p.row(f1[static_cast<std::size_t>(m)]);
  const RowMatrixI b1 = ball_query(p, c, 0.1f, 32);
  omp_set_num_threads(2);
  const std::vector<int> f2 = farthest_point_sampling(p, 512);
  const RowMatrixI b2 = ball_query(p, c, 0.1f, 32);
  omp_set_num_threads(saved);
  CHECK(f1 == f2);
  CHECK(b1 == b2);
}

TEST_CASE("point sampling rejects bad arguments", "[point_sampling]") {
  const RowMatrixF p = random_cloud(10, 1);
  CHECK_THROWS_AS(farthest_point_sampling(p, 0), std::invalid_argument);
  CHECK_THROWS_AS(farthest_point_sampling(p, 11), std::invalid_argument);
  CHECK_THROWS_AS(farthest_point_sampling(RowMatrixF::Zero(10, 2), 3), std::invalid_argument);
  CHECK_THROWS_AS(ball_query(p, p, 0.0f, 4), std::invalid_argument);
  CHECK_THROWS_AS(ball_query(p, p, 0.1f, 0), std::invalid_argument);
  CHECK_THROWS_AS(ball_query(p, RowMatrixF::Zero(3, 4), 0.1f, 4), std::invalid_argument);
}
