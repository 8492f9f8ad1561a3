// Eigenvalues of a dense symmetric matrix (see symmetric_eigenvalues.hpp for the method).
#include "metrics/symmetric_eigenvalues.hpp"

// At -O1 (the sanitizer build) clang runs no loop vectoriser and warns that the `omp simd` below was
// not honoured; the loop is correct either way.
#if defined(__clang__)
#pragma clang diagnostic ignored "-Wpass-failed"
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace unihm {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Reflector H = I - tau v v^T with H x = (beta, 0, ..., 0), v[0] = 1 (LAPACK's dlarfg convention);
// x is a(first:, col), v is written at the same rows of `v`.
void householder(const MatrixXd& a, Index col, Index first, VectorXd& v, double& tau, double& beta) {
  const Index m = a.rows() - first;
  const double alpha = a(first, col);
  const double xnorm = m > 1 ? a.col(col).segment(first + 1, m - 1).norm() : 0.0;
  v.segment(first, m).setZero();
  v[first] = 1.0;
  if (xnorm == 0.0) {
    tau = 0.0;
    beta = alpha;
    return;
  }
  beta = -std::copysign(std::hypot(alpha, xnorm), alpha);
  tau = (beta - alpha) / beta;
  v.segment(first + 1, m - 1) = a.col(col).segment(first + 1, m - 1) / (alpha - beta);
}

// Columns j and j + 1 (rows j..n-1 and j+1..n-1) of one tridiagonalisation step: apply the previous
// step's rank-2 update A -= vp wp^T + wp vp^T, then accumulate p = A v from the updated columns
// (their dot products with v into p[j], p[j+1], their scatter below). One pass reads each column once
// and p once per pair; the two dot products are independent chains.
// The pointers never overlap (two matrix columns and four vectors); saying so lets clang vectorise too.
inline void update_and_multiply_pair(double* __restrict c0, double* __restrict c1, Eigen::Index j,
                                     Eigen::Index n, const double* __restrict vp,
                                     const double* __restrict wp, const double* __restrict v,
                                     double* __restrict p) {
  const double w0 = wp[j], vp0 = vp[j], v0 = v[j];
  const double w1 = wp[j + 1], vp1 = vp[j + 1], v1 = v[j + 1];
  c0[j] -= vp[j] * w0 + wp[j] * vp0;
  const double x01 = c0[j + 1] - (vp[j + 1] * w0 + wp[j + 1] * vp0);  // row j+1 of column j
  c0[j + 1] = x01;
  c1[j + 1] -= vp[j + 1] * w1 + wp[j + 1] * vp1;
  double dot0 = c0[j] * v0 + x01 * v[j + 1];
  double dot1 = c1[j + 1] * v1;
  p[j + 1] += x01 * v0;
#pragma omp simd reduction(+ : dot0, dot1)
  for (Eigen::Index k = j + 2; k < n; ++k) {
    const double x0 = c0[k] - (vp[k] * w0 + wp[k] * vp0);
    const double x1 = c1[k] - (vp[k] * w1 + wp[k] * vp1);
    c0[k] = x0;
    c1[k] = x1;
    dot0 += x0 * v[k];
    dot1 += x1 * v[k];
    p[k] += x0 * v0 + x1 * v1;
  }
  p[j] += dot0;
  p[j + 1] += dot1;
}

// The last column alone when the trailing size is odd.
inline void update_and_multiply(double* col, Eigen::Index j, Eigen::Index n, const double* vp,
                                const double* wp, const double* v, double* p) {
  const double wj = wp[j], vpj = vp[j], vj = v[j];
  col[j] -= vp[j] * wj + wp[j] * vpj;
  double dot = col[j] * vj;
  for (Eigen::Index k = j + 1; k < n; ++k) {
    const double x = col[k] - (vp[k] * wj + wp[k] * vpj);
    col[k] = x;
    dot += x * v[k];
    p[k] += x * vj;
  }
  p[j] += dot;
}

// Diagonal d and sub-diagonal e of Q^T A Q, A's lower triangle in `a` (overwritten). One thread:
// each step is a pass over a shrinking triangle, and a barrier per step costs more here (several
// microseconds on a virtual machine) than the pass itself for most steps.
void tridiagonalize(MatrixXd& a, VectorXd& d, VectorXd& e) {
  const Index n = a.rows();
  d.resize(n);
  e.resize(n - 1);
  VectorXd v = VectorXd::Zero(n), w = VectorXd::Zero(n);
  VectorXd v_prev = VectorXd::Zero(n), w_prev = VectorXd::Zero(n);  // the pending rank-2 update
  VectorXd p = VectorXd::Zero(n);
  double tau = 0;
  for (Index i = 0; i + 1 < n; ++i) {
    auto col = a.col(i).tail(n - i);  // column i gets the pending update before its reflector
    col -= v_prev.tail(n - i) * w_prev[i] + w_prev.tail(n - i) * v_prev[i];
    d[i] = a(i, i);
    householder(a, i, i + 1, v, tau, e[i]);
    p.tail(n - i - 1).setZero();
    Index j = i + 1;
    for (; j + 1 < n; j += 2)
      update_and_multiply_pair(&a(0, j), &a(0, j + 1), j, n, v_prev.data(), w_prev.data(), v.data(),
                               p.data());
    if (j < n) update_and_multiply(&a(0, j), j, n, v_prev.data(), w_prev.data(), v.data(), p.data());
    auto wt = w.tail(n - i - 1);
    wt = tau * p.tail(n - i - 1);
    const double alpha = -0.5 * tau * wt.dot(v.tail(n - i - 1));
    wt += alpha * v.tail(n - i - 1);  // w = tau A v - (tau^2 / 2)(v^T A v) v
    std::swap(v, v_prev);
    std::swap(w, w_prev);
  }
  a(n - 1, n - 1) -= 2.0 * v_prev[n - 1] * w_prev[n - 1];
  d[n - 1] = a(n - 1, n - 1);
}

// Eigenvalues of [[a, b], [b, c]], rt1 the larger in magnitude (LAPACK's dlae2).
void eigenvalues_2x2(double a, double b, double c, double& rt1, double& rt2) {
  const double sm = a + c, adf = std::abs(a - c), ab = std::abs(b + b);
  const double acmx = std::abs(a) > std::abs(c) ? a : c;
  const double acmn = std::abs(a) > std::abs(c) ? c : a;
  double rt;
  if (adf > ab)
    rt = adf * std::sqrt(1.0 + (ab / adf) * (ab / adf));
  else if (adf < ab)
    rt = ab * std::sqrt(1.0 + (adf / ab) * (adf / ab));
  else
    rt = ab * std::sqrt(2.0);
  if (sm == 0) {
    rt1 = 0.5 * rt;
    rt2 = -0.5 * rt;
    return;
  }
  rt1 = sm < 0 ? 0.5 * (sm - rt) : 0.5 * (sm + rt);
  rt2 = (acmx / rt1) * acmn - (b / rt1) * b;  // the smaller one without cancellation
}

// Root-free implicit QL on the unreduced block [l, lend] of d, with e2 the squared off-diagonals.
// Eigenvalues converge at the top (l), so the block is first turned so its smaller end is on top.
bool ql_block(double* d, double* e2, Index l, Index lend, Index& sweeps, Index max_sweeps) {
  constexpr double eps = std::numeric_limits<double>::epsilon() / 2;  // LAPACK's dlamch('E')
  constexpr double eps2 = eps * eps;
  if (std::abs(d[lend]) < std::abs(d[l])) {
    std::reverse(d + l, d + lend + 1);
    std::reverse(e2 + l, e2 + lend);
  }
  while (l <= lend) {
    Index m = l;
    while (m < lend && std::abs(e2[m]) > eps2 * std::abs(d[m] * d[m + 1])) ++m;
    if (m < lend) e2[m] = 0;
    if (m == l) {  // d[l] has converged
      ++l;
      continue;
    }
    if (m == l + 1) {  // a 2x2 block: closed form
      double rt1, rt2;
      eigenvalues_2x2(d[l], std::sqrt(e2[l]), d[l + 1], rt1, rt2);
      d[l] = rt1;
      d[l + 1] = rt2;
      e2[l] = 0;
      l += 2;
      continue;
    }
    if (++sweeps > max_sweeps) return false;
    // Wilkinson-type shift from the top 2x2, then one sweep chasing the bulge from m up to l.
    const double p = d[l], rte = std::sqrt(e2[l]);
    double sigma = (d[l + 1] - p) / (2.0 * rte);
    sigma = p - rte / (sigma + std::copysign(std::hypot(sigma, 1.0), sigma));
    double c = 1, s = 0, gamma = d[m] - sigma, pp = gamma * gamma;
    for (Index i = m - 1; i >= l; --i) {
      const double bb = e2[i], r = pp + bb;
      if (i != m - 1) e2[i + 1] = s * r;
      const double oldc = c, oldgam = gamma, alpha = d[i];
      const double inv_r = 1.0 / r;
      c = pp * inv_r;
      s = bb * inv_r;
      gamma = c * (alpha - sigma) - s * oldgam;
      d[i + 1] = oldgam + (alpha - gamma);
      pp = c != 0 ? (gamma * gamma) / c : oldc * bb;
    }
    e2[l] = s * pp;
    d[l] = sigma + gamma;
  }
  return true;
}

}  // namespace

bool tridiagonal_eigenvalues(VectorXd d, const VectorXd& e, VectorXd& eigenvalues) {
  constexpr double eps = std::numeric_limits<double>::epsilon() / 2;
  const Index n = d.size();
  VectorXd e2 = VectorXd::Zero(std::max<Index>(n, 1));
  Index sweeps = 0;
  const Index max_sweeps = 30 * n;
  Index l1 = 0;
  while (l1 < n) {
    // The unreduced block starting at l1 ends at the first negligible off-diagonal.
    Index m = l1;
    for (; m + 1 < n; ++m) {
      const double t = std::abs(e[m]);
      if (t == 0 || t <= std::sqrt(std::abs(d[m])) * std::sqrt(std::abs(d[m + 1])) * eps) break;
    }
    for (Index i = l1; i < m; ++i) e2[i] = e[i] * e[i];
    if (m > l1 && !ql_block(d.data(), e2.data(), l1, m, sweeps, max_sweeps)) return false;
    l1 = m + 1;
  }
  std::sort(d.data(), d.data() + n);
  eigenvalues = std::move(d);
  return true;
}

bool symmetric_eigenvalues(MatrixXd& a, VectorXd& eigenvalues) {
  const Index n = a.rows();
  if (n == 0) {
    eigenvalues.resize(0);
    return true;
  }
  double top = 0;
  for (Index j = 0; j < n; ++j) {
    for (Index i = j; i < n; ++i) {
      if (!std::isfinite(a(i, j))) return false;
      top = std::max(top, std::abs(a(i, j)));
    }
  }
  if (top == 0) {
    eigenvalues = VectorXd::Zero(n);
    return true;
  }
  // Scale by a power of two (exact) so the largest entry is in [0.5, 1): the squares taken by the
  // norms and by the QL iteration neither overflow nor lose the small entries to underflow early.
  int exponent = 0;
  std::frexp(top, &exponent);
  for (Index j = 0; j < n; ++j) a.col(j).tail(n - j) *= std::ldexp(1.0, -exponent);
  VectorXd d, e;
  tridiagonalize(a, d, e);
  if (!tridiagonal_eigenvalues(std::move(d), e, eigenvalues)) return false;
  eigenvalues *= std::ldexp(1.0, exponent);
  return true;
}

}  // namespace unihm
