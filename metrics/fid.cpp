// Frechet distance between Gaussian fits of two embedding sets (docs/protocol.md 1.1).
//
// The reference (Guo et al. and its copies) computes
//   mu = np.mean(act, axis=0)            float32, rows summed in order, divided by N
//   sigma = np.cov(act, rowvar=False)    float64, centred X^T X * (1 / (N - 1))
//   fid = diff.dot(diff) + tr(S1) + tr(S2) - 2 tr(scipy.linalg.sqrtm(S1 @ S2).real)
// Here the trace of the matrix square root is taken through symmetric eigenproblems, which is
// mathematically the same number (S1 S2 is similar to the PSD matrix S1^(1/2) S2 S1^(1/2)) and does not
// suffer from the non-symmetric Schur route's spurious imaginary parts.
// GCC 12 reports false "may be used uninitialized" warnings inside Eigen's AVX-512 packet code
// (_mm512_undefined_pd) when the eigen solvers are instantiated; they are noise.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "metrics/fid.hpp"

#include <omp.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "metrics/numpy_float32.hpp"
#include "metrics/symmetric_eigenvalues.hpp"

namespace unihm {
namespace {

using MatD = Eigen::MatrixXd;

constexpr Eigen::Index kBlock = 64;  // fixed column blocks: results do not depend on thread count

// Columns [c0, c1) of np.mean(act, axis=0) on a C-order float32 array (per column: acc = 0;
// acc += row[r] in row order, in float32; then acc / float(N)) and of the float64 mean np.cov takes
// (the same order, in float64). Columns are independent, so any split among threads gives the same bits.
UNIHM_NO_FP_CONTRACT void column_means(const float* data, Eigen::Index rows, Eigen::Index cols,
                                       Eigen::Index c0, Eigen::Index c1, float* mean32,
                                       double* mean64) {
  UNIHM_NO_FP_CONTRACT_BODY
  std::fill(mean32 + c0, mean32 + c1, 0.0f);
  std::fill(mean64 + c0, mean64 + c1, 0.0);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const float* row = data + r * cols;
    for (Eigen::Index c = c0; c < c1; ++c) {
      mean32[c] += row[c];
      mean64[c] += static_cast<double>(row[c]);
    }
  }
  const float n32 = static_cast<float>(rows);
  const double n64 = static_cast<double>(rows);
  for (Eigen::Index c = c0; c < c1; ++c) {
    mean32[c] /= n32;
    mean64[c] /= n64;
  }
}

// Sequential float32 dot product with each product rounded before the add, as the reference BLAS
// sdot that numpy calls for a 1-D float32 dot.
UNIHM_NO_FP_CONTRACT float dot_f32_sequential(const float* a, const float* b, Eigen::Index n) {
  UNIHM_NO_FP_CONTRACT_BODY
  float acc = 0.0f;
  for (Eigen::Index i = 0; i < n; ++i) {
    const float p = a[i] * b[i];
    acc += p;
  }
  return acc;
}

template <typename T>
bool all_finite(const T* p, Eigen::Index n) {
  for (Eigen::Index i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

bool all_finite(const MatD& m) {
  const double* p = m.data();
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

// out = 0.5 (a + a^T), by 64 x 64 tiles so the transposed reads stay in cache. With out == a and
// only a's upper triangle meaningful, pass upper_only: the upper triangle is mirrored.
void symmetric_part(const MatD& a, MatD& out, bool upper_only = false) {
  const Eigen::Index n = a.rows();
  if (&out != &a) out.resize(n, n);
  for (Eigen::Index j0 = 0; j0 < n; j0 += kBlock) {
    for (Eigen::Index i0 = j0; i0 < n; i0 += kBlock) {
      const Eigen::Index j1 = std::min(n, j0 + kBlock), i1 = std::min(n, i0 + kBlock);
      for (Eigen::Index j = j0; j < j1; ++j) {
        for (Eigen::Index i = std::max(i0, j); i < i1; ++i) {
          const double v = upper_only ? a(j, i) : 0.5 * (a(i, j) + a(j, i));
          out(i, j) = v;
          out(j, i) = v;
        }
      }
    }
  }
}

// C = A^T * B (both column-major, many rows), blocked over the columns of B.
void blocked_transpose_product(const MatD& a, const MatD& b, MatD& c) {
  c.resize(a.cols(), b.cols());
  const Eigen::Index nblocks = (b.cols() + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index blk = 0; blk < nblocks; ++blk) {
    const Eigen::Index c0 = blk * kBlock;
    const Eigen::Index w = std::min(kBlock, b.cols() - c0);
    c.middleCols(c0, w).noalias() = a.transpose() * b.middleCols(c0, w);
  }
}

// The lower triangle (diagonal blocks whole) of M = L^T S L for lower-triangular L, in two products
// that skip L's zero blocks: T = S L by column blocks (T[:, J] = S[:, j0:] L[j0:, J]), then
// M[I, :I] = L[i0:, I]^T T[i0:, :I] by block rows. Fixed blocks, so bitwise stable across threads.
void lower_congruence(const MatD& l, const MatD& s, MatD& m) {
  const Eigen::Index n = l.rows();
  const Eigen::Index nblocks = (n + kBlock - 1) / kBlock;
  MatD t(n, n);
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index blk = 0; blk < nblocks; ++blk) {
    const Eigen::Index j0 = blk * kBlock, w = std::min(kBlock, n - j0);
    t.middleCols(j0, w).noalias() = s.rightCols(n - j0) * l.block(j0, j0, n - j0, w);
  }
  m.resize(n, n);
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index blk = 0; blk < nblocks; ++blk) {
    const Eigen::Index i0 = blk * kBlock, w = std::min(kBlock, n - i0);
    m.block(i0, 0, w, i0 + w).noalias() =
        l.block(i0, i0, n - i0, w).transpose() * t.block(i0, 0, n - i0, i0 + w);
  }
}

double max_abs(const Eigen::VectorXd& v) {
  double m = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i) m = std::max(m, std::abs(v[i]));
  return m;
}

struct TraceSqrtResult {
  double trace = 0;
  double clamped = 0;        // sum of |lambda| of negative eigenvalues set to 0 (both eigenproblems)
  double worst_relative = 0;  // max over both problems of |most negative lambda| / max |lambda|
  bool finite = true;
};

// tr(sqrtm(S1 S2)) by symmetric eigenproblems. With S1 = V diag(l) V^T and W = V diag(sqrt(l+)),
// W^T S2 W is similar to S1^(1/2) S2 S1^(1/2) (conjugated by V), so its eigenvalues are those of
// S1 S2 and one product is saved.
//
// Fast path: when S1 has a Cholesky factor S1 = L L^T (positive definite to working precision),
// W = L serves the same purpose (L^T S2 L is similar to S1 S2 too) and costs a fraction of the
// eigendecomposition. Cholesky is backward stable when it completes, so this is as accurate as the
// eigen route; a non-positive pivot (singular or indefinite S1) falls back to nuclear_norm_route.
// Smallest squared Cholesky pivot, relative to S1's largest variance, for the fast path.
constexpr double kCholeskyPivotFloor = 1e-6;

// A PSD square root factor H (H H^T = S) from the symmetric eigenproblem, negative eigenvalues
// clamped (their size recorded in `out`).
bool half_factor(const MatD& s, MatD& h, TraceSqrtResult& out) {
  Eigen::SelfAdjointEigenSolver<MatD> es(s, Eigen::ComputeEigenvectors);
  if (es.info() != Eigen::Success) return false;
  Eigen::VectorXd l = es.eigenvalues();
  const double top = max_abs(l);
  for (Eigen::Index i = 0; i < l.size(); ++i) {
    if (l[i] < 0) {
      out.clamped += -l[i];
      if (top > 0) out.worst_relative = std::max(out.worst_relative, -l[i] / top);
      l[i] = 0;
    }
  }
  // Only the columns of positive eigenvalues: the others are zero, and dropping them shrinks the
  // SVD that follows (to about half its size when S is singular, say N < D) without changing its
  // nonzero singular values.
  const Eigen::Index n = l.size();
  Eigen::Index first = 0;  // eigenvalues are ascending
  while (first < n && !(l[first] > 0)) ++first;
  h = es.eigenvectors().rightCols(n - first) * l.tail(n - first).cwiseSqrt().asDiagonal();
  return true;
}

// S = L L^T when S is positive definite to working precision: every squared pivot above
// kCholeskyPivotFloor times the largest variance (Cholesky's backward error, n eps |S|, would otherwise
// reach the product's near-zero eigenvalues, whose square roots magnify it).
bool cholesky_factor(const MatD& s, MatD& l) {
  Eigen::LLT<MatD> llt(s);
  if (llt.info() != Eigen::Success) return false;
  l = llt.matrixL();
  const double floor = kCholeskyPivotFloor * s.diagonal().maxCoeff();
  for (Eigen::Index i = 0; i < l.rows(); ++i)
    if (!(std::isfinite(l(i, i)) && l(i, i) * l(i, i) > floor)) return false;
  return true;
}

// tr sqrtm(S1 S2) as the nuclear norm of H2^T H1 (the sum of its singular values) for any factors
// H_k H_k^T = S_k: the singular values of H2^T H1 are the square roots of the eigenvalues of
// H1^T S2 H1, which shares its nonzero spectrum with S1 S2.
void add_singular_value_sum(const MatD& h1, const MatD& h2, TraceSqrtResult& out) {
  MatD a;
  blocked_transpose_product(h2, h1, a);  // H2^T H1
  if (!all_finite(a)) {
    out.finite = false;
    return;
  }
  if (a.size() == 0) return;  // a zero covariance: the trace is 0
  Eigen::BDCSVD<MatD> svd(a);
  out.trace = svd.singularValues().sum();
  out.finite = std::isfinite(out.trace);
}

// Singular or ill-conditioned S1: the nuclear norm of H2^T H1 with H1, H2 the eigen square-root
// factors. The route through the eigenvalues of W^T S2 W would take square roots of its near-zero
// eigenvalues, turning their absolute round-off eps |S1| |S2| into errors of sqrt(eps |S1| |S2|) that
// differ from CPU to CPU; singular values carry their round-off (eps |H1| |H2|) unamplified into the sum.
TraceSqrtResult nuclear_norm_route(const MatD& s1, const MatD& s2) {
  TraceSqrtResult out;
  MatD h1, h2;
  if (!half_factor(s1, h1, out) || !half_factor(s2, h2, out)) {
    out.finite = false;
    return out;
  }
  add_singular_value_sum(h1, h2, out);
  return out;
}

// One side's factor for the data route: its centred rows when kept (H = X^T / sqrt(N - 1), D x N),
// else Cholesky's L, else the eigen square root.
bool side_factor(const MatD& s, const MatD& centred, MatD& h, TraceSqrtResult& out) {
  if (centred.size() > 0) {
    h = centred.transpose() * (1.0 / std::sqrt(static_cast<double>(centred.rows() - 1)));
    return true;
  }
  return cholesky_factor(s, h) || half_factor(s, h, out);
}

// A side with few rows (N <= D) gives its factor straight from its data: the nuclear norm of an
// N2 x N1 (or D x N1) product, with no eigendecomposition of the singular covariance at all.
TraceSqrtResult data_route(const MatD& s1, const MatD& c1, const MatD& s2, const MatD& c2) {
  TraceSqrtResult out;
  MatD h1, h2;
  if (!side_factor(s1, c1, h1, out) || !side_factor(s2, c2, h2, out)) {
    out.finite = false;
    return out;
  }
  add_singular_value_sum(h1, h2, out);
  return out;
}

TraceSqrtResult trace_sqrt_product(const MatD& s1, const MatD& s2) {
  TraceSqrtResult out;
  const Eigen::Index n = s1.rows();
  MatD w;
  // With a tiny pivot (near-singular S1) the nuclear-norm route is more accurate.
  if (!cholesky_factor(s1, w)) return nuclear_norm_route(s1, s2);
  MatD m;
  lower_congruence(w, s2, m);  // the lower triangle of W^T S2 W
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!all_finite(m.col(j).tail(n - j).data(), n - j)) {
      out.finite = false;
      return out;
    }
  }
  Eigen::VectorXd l2;
  // The QL iteration not converging within 30 n sweeps has not been seen; the slower route stays.
  if (!symmetric_eigenvalues(m, l2)) return nuclear_norm_route(s1, s2);
  const double max2 = max_abs(l2);
  double trace = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (l2[i] > 0) {
      trace += std::sqrt(l2[i]);
    } else if (l2[i] < 0) {
      out.clamped += -l2[i];
      if (max2 > 0) out.worst_relative = std::max(out.worst_relative, -l2[i] / max2);
    }
  }
  out.trace = trace;
  out.finite = std::isfinite(trace);
  return out;
}

// Negative eigenvalues of a covariance or of the product within this fraction of the largest
// magnitude are round-off (about n * 1e-16 for n = 512); beyond it the input was not PSD.
constexpr double kSignificantNegative = 1e-10;

}  // namespace

GaussianStats gaussian_stats(const ConstRowsF& activations) {
  const Eigen::Index n = activations.rows();
  const Eigen::Index d = activations.cols();
  if (n < 2) throw std::invalid_argument("gaussian_stats: need at least 2 rows for a covariance");
  if (d < 1) throw std::invalid_argument("gaussian_stats: need at least 1 column");
  // Work from a contiguous row-major copy only if the view is strided.
  RowMatrixF contiguous;
  const float* data = activations.data();
  if (activations.outerStride() != d) {
    contiguous = activations;
    data = contiguous.data();
  }

  GaussianStats stats;
  stats.mu.resize(d);
  // np.cov: float64 copy, column means, centred, X^T X, then multiplied by 1 / (N - 1). Each column
  // block gets its means and its centred float64 copy from one thread.
  Eigen::VectorXd mean(d);
  MatD xc(n, d);  // column-major: column blocks are contiguous for the block products
  const Eigen::Index nblocks = (d + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (Eigen::Index blk = 0; blk < nblocks; ++blk) {
    const Eigen::Index c0 = blk * kBlock;
    const Eigen::Index c1 = std::min(d, c0 + kBlock);
    column_means(data, n, d, c0, c1, stats.mu.data(), mean.data());
    // Eight rows at a time, so each column's writes fill whole cache lines of the column-major copy.
    for (Eigen::Index r0 = 0; r0 < n; r0 += 8) {
      const Eigen::Index r1 = std::min(n, r0 + 8);
      for (Eigen::Index c = c0; c < c1; ++c) {
        double* out = &xc(r0, c);
        for (Eigen::Index r = r0; r < r1; ++r) out[r - r0] = static_cast<double>(data[r * d + c]) - mean[c];
      }
    }
  }
  // A float32 sum in float64 cannot overflow, so a mean is finite exactly when its column is.
  if (!all_finite(mean.data(), d))
    throw std::invalid_argument("gaussian_stats: activations contain NaN or inf");

  // The upper triangle by block rows: block row bi is one single-threaded product of its 64 columns
  // with all columns from its diagonal block on (fixed shapes: the bits do not depend on the thread
  // count), mirrored into the lower triangle afterwards.
  MatD& sigma = stats.sigma;
  sigma.resize(d, d);
  const double scale = 1.0 / static_cast<double>(n - 1);
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index bi = 0; bi < nblocks; ++bi) {
    const Eigen::Index i0 = bi * kBlock, wi = std::min(kBlock, d - i0);
    auto rows = sigma.block(i0, i0, wi, d - i0);
    rows.noalias() = xc.middleCols(i0, wi).transpose() * xc.rightCols(d - i0);
    rows *= scale;
  }
  symmetric_part(sigma, sigma, /*upper_only=*/true);
  if (n <= d) stats.centred = std::move(xc);
  return stats;
}

namespace {

// The distance for both public faces; c1, c2 are the sides' centred rows or empty.
double frechet_core(const Eigen::VectorXf& mu1, const MatD& sigma1, const MatD& c1,
                    const Eigen::VectorXf& mu2, const MatD& sigma2, const MatD& c2,
                    FrechetDiagnostics* diagnostics) {
  const Eigen::Index d = mu1.size();
  if (mu2.size() != d || sigma1.rows() != d || sigma1.cols() != d || sigma2.rows() != d ||
      sigma2.cols() != d) {
    std::ostringstream msg;
    msg << "frechet_distance: mismatched sizes: mu1 " << mu1.size() << ", mu2 " << mu2.size()
        << ", sigma1 " << sigma1.rows() << "x" << sigma1.cols() << ", sigma2 " << sigma2.rows() << "x"
        << sigma2.cols();
    throw std::invalid_argument(msg.str());
  }
  if (d == 0) throw std::invalid_argument("frechet_distance: empty inputs");
  if (!all_finite(mu1.data(), d) || !all_finite(mu2.data(), d) || !all_finite(sigma1) ||
      !all_finite(sigma2))
    throw std::invalid_argument("frechet_distance: mu or sigma contains NaN or inf");
  for (const MatD* c : {&c1, &c2}) {
    if (c->size() > 0 && (c->cols() != d || c->rows() < 2 || !all_finite(*c))) {
      std::ostringstream msg;
      msg << "frechet_distance: centred rows of " << c->rows() << "x" << c->cols()
          << " for D = " << d << " (need at least 2 rows of D finite values)";
      throw std::invalid_argument(msg.str());
    }
  }

  FrechetDiagnostics local;
  FrechetDiagnostics& diag = diagnostics ? *diagnostics : local;
  diag = FrechetDiagnostics{};

  // diff.dot(diff) in float32, as the reference's numpy/BLAS sdot.
  const Eigen::VectorXf diff = mu1 - mu2;
  const float mean_term = dot_f32_sequential(diff.data(), diff.data(), d);
  double tr1 = 0, tr2 = 0;
  for (Eigen::Index i = 0; i < d; ++i) {
    tr1 += sigma1(i, i);
    tr2 += sigma2(i, i);
  }

  // Only the symmetric part of each covariance is used (np.cov output is symmetric up to round-off).
  MatD s1, s2;
  const bool data = c1.size() > 0 || c2.size() > 0;
  if (!data || c1.size() == 0) symmetric_part(sigma1, s1);
  if (!data || c2.size() == 0) symmetric_part(sigma2, s2);
  TraceSqrtResult tr = data ? data_route(s1, c1, s2, c2) : trace_sqrt_product(s1, s2);
  std::ostringstream warning;
  if (!tr.finite) {
    // The reference retries sqrtm with 1e-6 on both diagonals when the first result is not finite;
    // the trace terms tr(S1), tr(S2) keep the unregularised matrices, as there.
    const double eps = 1e-6;
    if (s1.size() == 0) symmetric_part(sigma1, s1);
    if (s2.size() == 0) symmetric_part(sigma2, s2);
    s1.diagonal().array() += eps;
    s2.diagonal().array() += eps;
    tr = trace_sqrt_product(s1, s2);
    diag.regularized = true;
    warning << "frechet_distance: the covariance product was singular; added 1e-6 to both diagonals"
               " (as the reference scripts do).";
    if (!tr.finite)
      throw std::invalid_argument(
          "frechet_distance: the trace term is not finite even after regularisation (overflow?)");
  }
  diag.clamped_negative_eigenvalues = tr.clamped;
  if (tr.worst_relative > kSignificantNegative) {
    // Where scipy's sqrtm of the non-symmetric product returns a complex matrix and the reference
    // script stops with "Imaginary component ...", this route clamps the negative eigenvalues to 0
    // and returns a finite real answer with this documented warning instead.
    if (warning.tellp() > 0) warning << " ";
    warning << "frechet_distance: clamped negative eigenvalues to 0 (sum of |lambda| = " << tr.clamped
            << ", largest relative to the spectrum = " << tr.worst_relative
            << "); a covariance is not positive semi-definite. The reference scripts would stop here "
               "with 'Imaginary component'.";
  }
  diag.warning = warning.str();
  return ((static_cast<double>(mean_term) + tr1) + tr2) - 2.0 * tr.trace;
}

}  // namespace

double frechet_distance(const Eigen::VectorXf& mu1, const Eigen::MatrixXd& sigma1,
                        const Eigen::VectorXf& mu2, const Eigen::MatrixXd& sigma2,
                        FrechetDiagnostics* diagnostics) {
  const MatD none;
  return frechet_core(mu1, sigma1, none, mu2, sigma2, none, diagnostics);
}

double frechet_distance(const GaussianStats& first, const GaussianStats& second,
                        FrechetDiagnostics* diagnostics) {
  return frechet_core(first.mu, first.sigma, first.centred, second.mu, second.sigma, second.centred,
                      diagnostics);
}

double fid(const ConstRowsF& gt, const ConstRowsF& gen, FrechetDiagnostics* diagnostics) {
  if (gt.cols() != gen.cols()) {
    std::ostringstream msg;
    msg << "fid: gt has " << gt.cols() << " columns, gen has " << gen.cols();
    throw std::invalid_argument(msg.str());
  }
  return frechet_distance(gaussian_stats(gt), gaussian_stats(gen), diagnostics);
}

}  // namespace unihm
