#include <catch2/catch.hpp>

#include <omp.h>

#include <cmath>
#include <limits>
#include <random>

#include "metrics/retrieval.hpp"

using unihm::RowMatrixF;

namespace {

// Points on the x axis (second coordinate 0): integer distances are exact in float32.
RowMatrixF on_axis(std::initializer_list<float> xs) {
  RowMatrixF m(static_cast<Eigen::Index>(xs.size()), 2);
  Eigen::Index i = 0;
  for (float x : xs) {
    m(i, 0) = x;
    m(i, 1) = 0;
    ++i;
  }
  return m;
}

RowMatrixF random_rows(int rows, int cols, unsigned seed, float scale = 1.0f) {
  std::mt19937 gen(seed);
  std::normal_distribution<float> normal(0.0f, scale);
  RowMatrixF m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = normal(gen);
  return m;
}

}  // namespace

// text 0 1 2 3, motion 0 3 5 2 -> distance rows [0 3 5 2], [1 2 4 1], [2 1 3 0], [3 0 2 1]:
// ranks of the diagonal 0, 2, 3, 1.
TEST_CASE("R-precision on a hand-made batch with known ranks", "[retrieval]") {
  const RowMatrixF text = on_axis({0, 1, 2, 3});
  const RowMatrixF motion = on_axis({0, 3, 5, 2});
  const RowMatrixF d = unihm::euclidean_distance_matrix(text, motion);
  CHECK(d(1, 1) == 2.0f);
  CHECK(d(2, 0) == 2.0f);
  CHECK(d(3, 2) == 2.0f);
  const auto s = unihm::retrieval_scores(text, motion, 4, 3);
  REQUIRE(s.r_precision.size() == 3);
  CHECK(s.r_precision[0] == 0.25);
  CHECK(s.r_precision[1] == 0.5);
  CHECK(s.r_precision[2] == 0.75);
  CHECK(s.matching_score == 1.5);  // (0 + 2 + 3 + 1) / 4
  CHECK(s.rows_used == 4);
  CHECK(unihm::r_precision(text, motion, 4, 2) == std::vector<double>{0.25, 0.5});
  CHECK(unihm::matching_score(text, motion, 4) == 1.5);
}

TEST_CASE("ties go to the true pair", "[retrieval]") {
  // row 0: distances [1, 1] (tie) -> rank 0; row 1: [5, 3] -> rank 0
  const auto s = unihm::retrieval_scores(on_axis({1, 5}), on_axis({0, 2}), 2, 1);
  CHECK(s.r_precision[0] == 1.0);
}

TEST_CASE("the last partial batch is dropped", "[retrieval]") {
  const RowMatrixF text = on_axis({0, 1, 2, 3, 7, 8, 9});
  RowMatrixF motion = on_axis({0, 3, 5, 2, 7, 8, 9});
  motion(5, 0) = std::numeric_limits<float>::quiet_NaN();  // inside the dropped batch: no effect
  const auto s = unihm::retrieval_scores(text, motion, 4, 3);
  CHECK(s.rows_used == 4);
  CHECK(s.r_precision == std::vector<double>{0.25, 0.5, 0.75});
  CHECK(s.matching_score == 1.5);
  // fewer rows than one batch: nothing to score
  const auto none = unihm::retrieval_scores(on_axis({0, 1}), on_axis({0, 1}), 4, 1);
  CHECK(none.rows_used == 0);
  CHECK(std::isnan(none.matching_score));
}

TEST_CASE("NaN distances: never before, a NaN diagonal after all finite entries", "[retrieval]") {
  const RowMatrixF text = on_axis({0, 1, 2, 3});
  RowMatrixF motion = on_axis({0, 3, 5, 2});
  motion(2, 1) = std::numeric_limits<float>::quiet_NaN();  // column 2 is NaN in every row
  // rows: [0 3 N 2] rank 0; [1 2 N 1] rank 2; [2 1 N 0] NaN diagonal -> rank 3; [3 0 N 1] rank 1
  const auto s = unihm::retrieval_scores(text, motion, 4, 3);
  CHECK(s.r_precision == std::vector<double>{0.25, 0.5, 0.75});
  CHECK(std::isnan(s.matching_score));
  // MLD's nan_to_num: column 2 becomes 0 -> ranks 0, 3, 0 (tie with itself), 2
  const auto z = unihm::retrieval_scores(text, motion, 4, 3, /*nan_to_zero=*/true);
  CHECK(z.r_precision == std::vector<double>{0.5, 0.5, 0.75});
  CHECK(z.matching_score == 0.75);
}

TEST_CASE("negative squared distances give NaN, without a clamp", "[retrieval]") {
  // |t|^2 + |m|^2 - 2 t.m in float32 for t == m can round below zero; whatever it gives, the
  // distance matrix must be sqrt of that expression, NaN included (as np.sqrt).
  const RowMatrixF t = random_rows(32, 512, 11, 30.0f);
  const RowMatrixF d = unihm::euclidean_distance_matrix(t, t);
  for (Eigen::Index i = 0; i < 32; ++i) {
    const float v = d(i, i);
    CHECK((std::isnan(v) || (v >= 0.0f && v < 1.0f)));
  }
}

TEST_CASE("shuffled variant reorders rows by the permutation", "[retrieval]") {
  const RowMatrixF text = random_rows(100, 16, 1);
  const RowMatrixF motion = RowMatrixF(0.5f * text + random_rows(100, 16, 2));
  std::vector<std::int64_t> perm(100);
  for (int i = 0; i < 100; ++i) perm[i] = (i * 37) % 100;  // 37 is coprime to 100
  RowMatrixF tp(100, 16), mp(100, 16);
  for (int r = 0; r < 100; ++r) {
    tp.row(r) = text.row(perm[r]);
    mp.row(r) = motion.row(perm[r]);
  }
  const auto shuffled = unihm::retrieval_scores_shuffled(text, motion, perm, 32, 3);
  const auto direct = unihm::retrieval_scores(tp, mp, 32, 3, true);
  CHECK(shuffled.r_precision == direct.r_precision);
  CHECK(shuffled.matching_score == direct.matching_score);
  CHECK(shuffled.rows_used == 96);
  std::vector<std::int64_t> bad = perm;
  bad[0] = bad[1];
  CHECK_THROWS_AS(unihm::retrieval_scores_shuffled(text, motion, bad, 32, 3), std::invalid_argument);
  CHECK_THROWS_AS(unihm::retrieval_scores_shuffled(text, motion, {0, 1}, 32, 3), std::invalid_argument);
}

TEST_CASE("retrieval checks shapes and arguments", "[retrieval]") {
  const RowMatrixF a = random_rows(64, 8, 1), b = random_rows(63, 8, 2), c = random_rows(64, 9, 3);
  CHECK_THROWS_AS(unihm::retrieval_scores(a, b), std::invalid_argument);
  CHECK_THROWS_AS(unihm::retrieval_scores(a, c), std::invalid_argument);
  CHECK_THROWS_AS(unihm::retrieval_scores(a, a, 0, 1), std::invalid_argument);
  CHECK_THROWS_AS(unihm::retrieval_scores(a, a, 2, 3), std::invalid_argument);
}

TEST_CASE("retrieval is bitwise identical for 1 and 2 threads", "[retrieval]") {
  const RowMatrixF text = random_rows(4640, 64, 5);
  const RowMatrixF motion = RowMatrixF(0.3f * text + random_rows(4640, 64, 6));
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = unihm::retrieval_scores(text, motion);
  omp_set_num_threads(2);
  const auto two = unihm::retrieval_scores(text, motion);
  omp_set_num_threads(saved);
  CHECK(one.r_precision == two.r_precision);
  CHECK(one.matching_score == two.matching_score);  // exact: per-batch sums reduced in batch order
  CHECK(one.rows_used == 4640);
  CHECK(one.r_precision[0] > 0.0);
  CHECK(one.r_precision[0] < one.r_precision[2]);
}
