// symmetric_eigenvalues and tridiagonal_eigenvalues against spectra known by construction, closed
// forms and Eigen's SelfAdjointEigenSolver. Both routes are backward stable, so each eigenvalue is
// within c n eps |A|_2 of the exact one; c = 8 holds on any x86-64 CPU with room (measured c < 1).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <catch2/catch.hpp>

#include <omp.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "metrics/symmetric_eigenvalues.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kEps = std::numeric_limits<double>::epsilon();

double tolerance(Eigen::Index n, double norm) { return 8.0 * static_cast<double>(n) * kEps * norm; }

MatrixXd random_orthogonal(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal;
  MatrixXd g(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) g(i, j) = normal(gen);
  Eigen::HouseholderQR<MatrixXd> qr(g);
  return qr.householderQ();
}

// Q diag(lambda) Q^T, exactly symmetric.
MatrixXd with_spectrum(const VectorXd& lambda, unsigned seed) {
  const MatrixXd q = random_orthogonal(static_cast<int>(lambda.size()), seed);
  MatrixXd a = q * lambda.asDiagonal() * q.transpose();
  return 0.5 * (a + a.transpose());
}

VectorXd eigenvalues_of(MatrixXd a) {
  VectorXd out;
  REQUIRE(unihm::symmetric_eigenvalues(a, out));
  return out;
}

VectorXd sorted(VectorXd v) {
  std::sort(v.data(), v.data() + v.size());
  return v;
}

}  // namespace

TEST_CASE("symmetric_eigenvalues recovers spectra built in", "[eigen]") {
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int n : {1, 2, 3, 17, 200}) {
    VectorXd spread(n), clustered(n), graded(n), signs(n);
    for (int i = 0; i < n; ++i) {
      spread[i] = uniform(gen);
      clustered[i] = i % 3 == 0 ? 0.5 : 0.5 + 1e-9 * i;  // repeated and nearly repeated values
      graded[i] = std::pow(10.0, -12.0 * i / std::max(1, n - 1));
      signs[i] = (i % 2 ? -1.0 : 1.0) * (1.0 + i);
    }
    for (const VectorXd* lambda : {&spread, &clustered, &graded, &signs}) {
      const double norm = lambda->cwiseAbs().maxCoeff();
      const VectorXd got = eigenvalues_of(with_spectrum(*lambda, 11u + n));
      const VectorXd want = sorted(*lambda);
      REQUIRE(got.size() == n);
      CHECK((got - want).cwiseAbs().maxCoeff() <= tolerance(n, norm));
    }
  }
}

TEST_CASE("symmetric_eigenvalues agrees with Eigen's solver on a 512-d covariance", "[eigen]") {
  std::mt19937 gen(3);
  std::normal_distribution<double> normal;
  MatrixXd x(1500, 512);
  for (int i = 0; i < x.rows(); ++i)
    for (int j = 0; j < x.cols(); ++j) x(i, j) = normal(gen) * (1.0 + 0.01 * j) + 0.3 * normal(gen);
  const MatrixXd s = x.transpose() * x / 1499.0;
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(s, Eigen::EigenvaluesOnly);
  const VectorXd got = eigenvalues_of(s);
  const double norm = es.eigenvalues().cwiseAbs().maxCoeff();
  CHECK((got - es.eigenvalues()).cwiseAbs().maxCoeff() <= 2 * tolerance(512, norm));
  CHECK(got.sum() == Approx(s.trace()).epsilon(1e-12));
}

TEST_CASE("symmetric_eigenvalues reads only the lower triangle and scales exactly", "[eigen]") {
  VectorXd lambda(40);
  for (int i = 0; i < 40; ++i) lambda[i] = std::sin(0.7 * i);
  const MatrixXd a = with_spectrum(lambda, 9);
  MatrixXd lower_only = a;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < j; ++i) lower_only(i, j) = std::numeric_limits<double>::quiet_NaN();
  const VectorXd reference = eigenvalues_of(a);
  CHECK(eigenvalues_of(lower_only) == reference);
  // A power-of-two scale leaves every rounding step unchanged, so the bits scale too.
  CHECK(eigenvalues_of(a * std::ldexp(1.0, 600)) == reference * std::ldexp(1.0, 600));
  CHECK(eigenvalues_of(a * std::ldexp(1.0, -600)) == reference * std::ldexp(1.0, -600));
  CHECK(eigenvalues_of(MatrixXd::Zero(6, 6)) == VectorXd::Zero(6));
}

TEST_CASE("symmetric_eigenvalues refuses non-finite input", "[eigen]") {
  MatrixXd a = MatrixXd::Identity(5, 5);
  a(3, 1) = std::numeric_limits<double>::infinity();
  VectorXd out;
  CHECK_FALSE(unihm::symmetric_eigenvalues(a, out));
}

TEST_CASE("symmetric_eigenvalues is bitwise the same for 1 and 2 threads", "[eigen]") {
  VectorXd lambda(300);
  for (int i = 0; i < 300; ++i) lambda[i] = 1.0 / (1.0 + i);
  const MatrixXd a = with_spectrum(lambda, 21);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const VectorXd one = eigenvalues_of(a);
  omp_set_num_threads(2);
  const VectorXd two = eigenvalues_of(a);
  omp_set_num_threads(saved);
  CHECK(one == two);
}

TEST_CASE("tridiagonal_eigenvalues: the 1-2-1 matrix, splits and Eigen's QL", "[eigen]") {
  const int n = 257;
  VectorXd d = VectorXd::Constant(n, 2.0), e = VectorXd::Constant(n - 1, -1.0), got;
  REQUIRE(unihm::tridiagonal_eigenvalues(d, e, got));
  VectorXd want(n);  // 2 - 2 cos(k pi / (n + 1)), k = 1..n
  for (int k = 1; k <= n; ++k) want[k - 1] = 2.0 - 2.0 * std::cos(k * M_PI / (n + 1));
  CHECK((got - sorted(want)).cwiseAbs().maxCoeff() <= tolerance(n, 4.0));

  // Zeros and tiny entries on the off-diagonal split the matrix into independent blocks.
  std::mt19937 gen(8);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int m = 1 + trial * 7;
    VectorXd dd(m), ee(std::max(0, m - 1));
    for (int i = 0; i < m; ++i) dd[i] = uniform(gen) * std::pow(10.0, trial % 4 - 2);
    for (int i = 0; i + 1 < m; ++i) ee[i] = i % 5 == 4 ? 0.0 : (i % 7 == 6 ? 1e-300 : uniform(gen));
    REQUIRE(unihm::tridiagonal_eigenvalues(dd, ee, got));
    Eigen::SelfAdjointEigenSolver<MatrixXd> es;
    es.computeFromTridiagonal(dd, ee, Eigen::EigenvaluesOnly);
    const double norm = std::max(dd.cwiseAbs().maxCoeff(), ee.size() ? ee.cwiseAbs().maxCoeff() : 0.0);
    CHECK((got - es.eigenvalues()).cwiseAbs().maxCoeff() <= 3 * tolerance(m, norm + 1e-300));
  }
}
