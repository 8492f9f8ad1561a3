// GCC 12 warns falsely inside Eigen's AVX-512 packet code (_mm512_undefined_pd).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <catch2/catch.hpp>

#include <omp.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <random>

#include "metrics/fid.hpp"

using unihm::RowMatrixF;

namespace {

// Correlated Gaussian rows x = z A + shift.
RowMatrixF correlated(int rows, int cols, unsigned seed, float shift, float mix_scale = 0.1f) {
  std::mt19937 gen(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  RowMatrixF z(rows, cols), a(cols, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) z(i, j) = normal(gen);
  for (int i = 0; i < cols; ++i)
    for (int j = 0; j < cols; ++j) a(i, j) = (i == j ? 1.0f : 0.0f) + mix_scale * normal(gen);
  RowMatrixF x = z * a;
  x.array() += shift;
  return x;
}

Eigen::MatrixXd random_orthogonal(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd g(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) g(i, j) = normal(gen);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  return qr.householderQ();
}

}  // namespace

TEST_CASE("gaussian_stats equals numpy's mean and cov definitions", "[fid]") {
  const RowMatrixF x = correlated(200, 24, 1, 0.5f);
  const auto s = unihm::gaussian_stats(x);
  REQUIRE(s.mu.size() == 24);
  REQUIRE(s.sigma.rows() == 24);
  for (int c = 0; c < 24; ++c) {
    float acc = 0;  // rows in order, float32, then / N
    for (int r = 0; r < 200; ++r) acc += x(r, c);
    CHECK(s.mu[c] == acc / 200.0f);
  }
  Eigen::MatrixXd xd = x.cast<double>();
  const Eigen::RowVectorXd mean = xd.colwise().mean();
  xd.rowwise() -= mean;
  const Eigen::MatrixXd cov = xd.transpose() * xd / 199.0;
  CHECK((s.sigma - cov).cwiseAbs().maxCoeff() < 1e-12 * cov.cwiseAbs().maxCoeff());
  CHECK(s.sigma == s.sigma.transpose());
  CHECK_THROWS_AS(unihm::gaussian_stats(x.topRows(1)), std::invalid_argument);
}

TEST_CASE("FID of a set with itself is ~0", "[fid]") {
  const RowMatrixF x = correlated(1000, 64, 2, 0.2f);
  const double f = unihm::fid(x, x);
  CHECK(std::abs(f) < 1e-9);
}

TEST_CASE("FID of commuting Gaussians equals the closed form", "[fid]") {
  const int n = 64;
  const Eigen::MatrixXd q = random_orthogonal(n, 3);
  Eigen::VectorXd a(n), b(n);
  Eigen::VectorXf mu1(n), mu2(n);
  for (int i = 0; i < n; ++i) {
    a[i] = 0.5 + 0.1 * i;
    b[i] = 2.0 + std::sin(double(i));
    mu1[i] = 0.25f * float(i % 5);
    mu2[i] = -0.5f * float(i % 3);
  }
  const Eigen::MatrixXd s1 = q * a.asDiagonal() * q.transpose();
  const Eigen::MatrixXd s2 = q * b.asDiagonal() * q.transpose();
  double expected = 0;
  for (int i = 0; i < n; ++i) {
    const double dm = double(mu1[i] - mu2[i]);
    expected += dm * dm + (std::sqrt(a[i]) - std::sqrt(b[i])) * (std::sqrt(a[i]) - std::sqrt(b[i]));
  }
  unihm::FrechetDiagnostics diag;
  CHECK(unihm::frechet_distance(mu1, s1, mu2, s2, &diag) == Approx(expected).epsilon(1e-10));
  CHECK(diag.warning.empty());
  CHECK_FALSE(diag.regularized);
}

TEST_CASE("diagonal covariances give the sum formula", "[fid]") {
  const int n = 10;
  Eigen::MatrixXd s1 = Eigen::MatrixXd::Zero(n, n), s2 = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXf mu1 = Eigen::VectorXf::Zero(n), mu2 = Eigen::VectorXf::Constant(n, 1.0f);
  double expected = 0;
  for (int i = 0; i < n; ++i) {
    s1(i, i) = 1.0 + i;
    s2(i, i) = 4.0 / (1.0 + i);
    expected += 1.0 + s1(i, i) + s2(i, i) - 2.0 * std::sqrt(s1(i, i) * s2(i, i));
  }
  CHECK(unihm::frechet_distance(mu1, s1, mu2, s2) == Approx(expected).epsilon(1e-12));
  // two unit Gaussians one apart in every coordinate: FID = n
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(n, n);
  CHECK(unihm::frechet_distance(mu1, id, mu2, id) == Approx(double(n)).epsilon(1e-12));
}

TEST_CASE("FID does not depend on the row order of gt", "[fid]") {
  const RowMatrixF gt = correlated(600, 32, 4, 0.0f);
  const RowMatrixF gen = correlated(500, 32, 5, 0.3f);
  RowMatrixF reversed = gt.colwise().reverse();
  const double f = unihm::fid(gt, gen);
  const double g = unihm::fid(reversed, gen);
  // only the float32 mean's summation order changes
  CHECK(g == Approx(f).epsilon(1e-6));
  CHECK(f > 1.0);
}

TEST_CASE("rank-deficient covariances (N < D) give a finite FID without warnings", "[fid]") {
  const RowMatrixF gt = correlated(100, 256, 6, 0.0f);
  const RowMatrixF gen = correlated(100, 256, 7, 0.2f);
  unihm::FrechetDiagnostics diag;
  const double f = unihm::fid(gt, gen, &diag);
  CHECK(std::isfinite(f));
  CHECK(f > 0);
  CHECK(diag.warning.empty());
  // The same set twice from the covariances alone is still ~0 although sigma is singular: the ~156
  // zero eigenvalues come back as round-off of order eps * |S|^2 whose square roots add up to ~1e-8
  // of the trace. From the rows (the data route) the trace term is the nuclear norm of the PSD
  // F F^T, its trace to round-off (n^2 eps relative, 2e-12 here).
  const auto s = unihm::gaussian_stats(gt);
  CHECK(std::abs(unihm::frechet_distance(s.mu, s.sigma, s.mu, s.sigma)) < 1e-6 * 2 * s.sigma.trace());
  CHECK(std::abs(unihm::fid(gt, gt)) < 1e-10 * 2 * s.sigma.trace());
}

namespace {

// Sum of singular values of B A^T in long double (JacobiSVD): the data route's trace term to far
// below float64 round-off.
double nuclear_norm_long_double(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const MatL p = b.cast<long double>() * a.cast<long double>().transpose();
  Eigen::JacobiSVD<MatL> svd(p);
  return static_cast<double>(svd.singularValues().sum());
}

}  // namespace

TEST_CASE("few rows: the FID's data route is the nuclear norm of the centred rows' product", "[fid]") {
  const RowMatrixF gt = correlated(100, 256, 6, 0.0f);
  const RowMatrixF gen = correlated(80, 256, 7, 0.2f);
  const auto a = unihm::gaussian_stats(gt);
  const auto b = unihm::gaussian_stats(gen);
  REQUIRE(a.centred.rows() == 100);
  REQUIRE(b.centred.rows() == 80);
  REQUIRE(a.centred.cols() == 256);
  CHECK(unihm::gaussian_stats(correlated(300, 256, 6, 0.0f)).centred.size() == 0);  // N > D: none
  // sigma is the centred rows' Gram matrix over N - 1 (the same products, so to a few ulps).
  const Eigen::MatrixXd gram = a.centred.transpose() * a.centred / 99.0;
  CHECK((gram - a.sigma).cwiseAbs().maxCoeff() < 1e-12 * a.sigma.cwiseAbs().maxCoeff());

  unihm::FrechetDiagnostics diag;
  const double f = unihm::fid(gt, gen, &diag);
  CHECK(diag.warning.empty());
  CHECK(diag.clamped_negative_eigenvalues == 0);  // nothing is factored, so nothing is clamped
  CHECK(f == unihm::frechet_distance(a, b));
  // The trace term against long double: with both means equal FID is tr S1 + tr S2 - 2 |F2 F1^T|_*.
  // Bound: the float64 product and SVD perturb F2 F1^T by at most (D + 2 N) eps |F1|_F |F2|_F, which
  // moves each of the 80 singular values at most that much (Weyl); FID carries the term twice; the
  // traces' sums add D eps each.
  auto b_same_mean = b;
  b_same_mean.mu = a.mu;
  const double same_mean = unihm::frechet_distance(a, b_same_mean);
  const Eigen::MatrixXd fa = a.centred / std::sqrt(99.0), fb = b.centred / std::sqrt(79.0);
  const double traces = a.sigma.trace() + b.sigma.trace();
  const double accurate = traces - 2 * nuclear_norm_long_double(fa, fb);
  const double eps = std::numeric_limits<double>::epsilon();
  const double bound = 2 * 80 * (256 + 2 * 100) * eps * fa.norm() * fb.norm() + 256 * eps * traces;
  CHECK(std::abs(same_mean - accurate) < bound);
  CHECK(bound < 1e-6 * same_mean);  // a bound that means something
  // The covariance route agrees to its own (square-root amplified) accuracy.
  CHECK(unihm::frechet_distance(a.mu, a.sigma, b.mu, b.sigma) == Approx(f).epsilon(1e-6));

  // One side with rows, the other only its covariance (a full-rank one: Cholesky's factor).
  const RowMatrixF many = correlated(600, 256, 8, 0.1f);
  auto c = unihm::gaussian_stats(many);
  const double mixed = unihm::frechet_distance(a, c);
  const double both_sigma = unihm::frechet_distance(a.mu, a.sigma, c.mu, c.sigma);
  CHECK(mixed == Approx(both_sigma).epsilon(1e-6));
  CHECK(unihm::frechet_distance(c, a) == Approx(mixed).epsilon(1e-12));  // symmetric to round-off

  // Malformed rows are named errors.
  auto bad = a;
  bad.centred = Eigen::MatrixXd::Zero(10, 255);
  CHECK_THROWS_AS(unihm::frechet_distance(bad, b), std::invalid_argument);
  bad.centred = Eigen::MatrixXd::Zero(1, 256);
  CHECK_THROWS_AS(unihm::frechet_distance(bad, b), std::invalid_argument);
  bad.centred = a.centred;
  bad.centred(3, 4) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(unihm::frechet_distance(bad, b), std::invalid_argument);
}

TEST_CASE("a covariance that is not PSD is clamped with a warning instead of crashing", "[fid]") {
  const int n = 8;
  Eigen::MatrixXd s1 = Eigen::MatrixXd::Identity(n, n);
  s1(0, 0) = -0.5;  // not a covariance: scipy's sqrtm would give an imaginary component
  const Eigen::MatrixXd s2 = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXf mu = Eigen::VectorXf::Zero(n);
  unihm::FrechetDiagnostics diag;
  const double f = unihm::frechet_distance(mu, s1, mu, s2, &diag);
  CHECK(std::isfinite(f));
  CHECK(diag.clamped_negative_eigenvalues == Approx(0.5));
  CHECK_FALSE(diag.warning.empty());
  CHECK(diag.warning.find("Imaginary component") != std::string::npos);
  // tr(S1) + tr(S2) - 2 * (7 ones + sqrt(0)) = 6.5 + 8 - 14
  CHECK(f == Approx(0.5).epsilon(1e-12));
}

TEST_CASE("NaN/inf and mismatched sizes are errors", "[fid]") {
  Eigen::VectorXf mu = Eigen::VectorXf::Zero(4);
  Eigen::MatrixXd s = Eigen::MatrixXd::Identity(4, 4);
  Eigen::MatrixXd bad = s;
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(unihm::frechet_distance(mu, bad, mu, s), std::invalid_argument);
  Eigen::VectorXf mu_inf = mu;
  mu_inf[0] = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(unihm::frechet_distance(mu_inf, s, mu, s), std::invalid_argument);
  CHECK_THROWS_AS(unihm::frechet_distance(mu, s, Eigen::VectorXf::Zero(3), s), std::invalid_argument);
  RowMatrixF x = correlated(20, 4, 1, 0.0f);
  RowMatrixF y = x;
  y(3, 1) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(unihm::fid(x, y), std::invalid_argument);
  CHECK_THROWS_AS(unihm::fid(x, correlated(20, 5, 1, 0.0f)), std::invalid_argument);
}

TEST_CASE("FID is bitwise identical for 1 and 2 threads", "[fid]") {
  const RowMatrixF gt = correlated(2000, 200, 8, 0.0f);  // 200 columns: a partial last block
  const RowMatrixF gen = correlated(1500, 200, 9, 0.1f);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto s1 = unihm::gaussian_stats(gt);
  const double f1 = unihm::fid(gt, gen);
  omp_set_num_threads(2);
  const auto s2 = unihm::gaussian_stats(gt);
  const double f2 = unihm::fid(gt, gen);
  omp_set_num_threads(saved);
  CHECK(s1.mu == s2.mu);
  CHECK(s1.sigma == s2.sigma);
  CHECK(f1 == f2);
  // Few rows (the data route), one of them a partial block.
  const RowMatrixF few_gt = correlated(150, 200, 10, 0.0f), few_gen = correlated(130, 200, 11, 0.1f);
  omp_set_num_threads(1);
  const double d1 = unihm::fid(few_gt, few_gen);
  omp_set_num_threads(2);
  const double d2 = unihm::fid(few_gt, few_gen);
  omp_set_num_threads(saved);
  CHECK(d1 == d2);
}
