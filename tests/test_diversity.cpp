#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "metrics/diversity.hpp"

using unihm::RowMatrixF;

namespace {
RowMatrixF random_rows(int rows, int cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  RowMatrixF m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = normal(gen);
  return m;
}
}  // namespace

TEST_CASE("diversity on hand-made pairs", "[diversity]") {
  RowMatrixF act(3, 2);
  act << 0, 0, 3, 4, 6, 8;
  CHECK(unihm::diversity(act, {0, 1}, {1, 2}) == 5.0);
  CHECK(unihm::diversity(act, {0, 2}, {2, 0}) == 10.0);
  // identical indices are kept and count as 0, as in the reference
  CHECK(unihm::diversity(act, {0, 1}, {0, 2}) == 2.5);
}

TEST_CASE("diversity draws first then second from the numpy stream", "[diversity]") {
  const RowMatrixF act = random_rows(400, 16, 3);
  unihm::NumpyRandomState a(1234), b(1234);
  const auto first = b.choice_without_replacement(400, 300);
  const auto second = b.choice_without_replacement(400, 300);
  CHECK(unihm::diversity(act, 300, a) == unihm::diversity(act, first, second));
  // the seed matters: another seed draws other pairs
  unihm::NumpyRandomState c(1235);
  CHECK(unihm::diversity(act, 300, c) != unihm::diversity(act, first, second));
}

TEST_CASE("diversity matches a double-precision sum up to float32 rounding", "[diversity]") {
  const RowMatrixF act = random_rows(50, 512, 9);
  std::vector<std::int64_t> first{0, 3, 7, 11}, second{1, 4, 9, 49};
  double expected = 0;
  for (std::size_t i = 0; i < first.size(); ++i) {
    double s = 0;
    for (int c = 0; c < 512; ++c) {
      const double d = double(act(first[i], c)) - double(act(second[i], c));
      s += d * d;
    }
    expected += std::sqrt(s);
  }
  expected /= 4;
  CHECK(unihm::diversity(act, first, second) == Approx(expected).epsilon(1e-6));
}

TEST_CASE("diversity checks its inputs", "[diversity]") {
  const RowMatrixF act = random_rows(300, 4, 1);
  unihm::NumpyRandomState rng(0);
  CHECK_THROWS_AS(unihm::diversity(act, 300, rng), std::invalid_argument);  // reference asserts N > D
  CHECK_NOTHROW(unihm::diversity(act, 299, rng));
  CHECK_THROWS_AS(unihm::diversity(act, {0, 1}, {1}), std::invalid_argument);
  CHECK_THROWS_AS(unihm::diversity(act, {0, 300}, {1, 2}), std::invalid_argument);
  CHECK_THROWS_AS(unihm::diversity(act, {-1}, {1}), std::invalid_argument);
}

TEST_CASE("multimodality on a hand-made (S, R, D) array", "[diversity]") {
  // S = 2 texts, R = 3 generations, D = 2: rows are [g0 | g1 | g2]
  RowMatrixF act(2, 6);
  act << 0, 0, 3, 4, 0, 0,  //
      1, 1, 1, 1, 7, 9;
  // pairs (0,1) and (2,1): text 0 -> 5, 5; text 1 -> 0, 10
  CHECK(unihm::multimodality(act, 3, {0, 2}, {1, 1}) == 5.0);
  CHECK_THROWS_AS(unihm::multimodality(act, 4, {0}, {1}), std::invalid_argument);  // 6 % 4 != 0
  CHECK_THROWS_AS(unihm::multimodality(act, 3, {0}, {3}), std::invalid_argument);
}

TEST_CASE("multimodality draws its pairs out of R from the numpy stream", "[diversity]") {
  const int S = 5, R = 30, D = 8;
  const RowMatrixF act = random_rows(S, R * D, 4);
  unihm::NumpyRandomState a(10), b(10);
  const auto first = b.choice_without_replacement(R, 10);
  const auto second = b.choice_without_replacement(R, 10);
  CHECK(unihm::multimodality(act, R, 10, a) == unihm::multimodality(act, R, first, second));
  unihm::NumpyRandomState c(0);
  CHECK_THROWS_AS(unihm::multimodality(act, R, 30, c), std::invalid_argument);
}
