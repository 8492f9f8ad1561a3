#pragma once
// Eigenvalues, without eigenvectors, of a dense symmetric matrix: all FID's trace term needs.
//
// Householder tridiagonalisation with the rank-2 update of one step fused into the symmetric
// matrix-vector product of the next (one pass over the trailing triangle per step, columns split
// among threads in fixed chunks), then the root-free QL iteration of Pal, Walker and Kahan (the
// algorithm of LAPACK's dsterf). Both are backward stable: each eigenvalue is within a small multiple
// of n * eps * max|a| of the exact one.
#include <Eigen/Core>

namespace unihm {

// Eigenvalues in ascending order of the symmetric matrix whose lower triangle is `a` (the strict
// upper triangle is not read). `a` is overwritten. The result is bitwise the same for any number of
// OpenMP threads. Returns false when the input is not finite or the QL iteration did not converge
// within 30 n sweeps (it always has in practice; callers fall back to another solver).
bool symmetric_eigenvalues(Eigen::MatrixXd& a, Eigen::VectorXd& eigenvalues);

// Eigenvalues in ascending order of the symmetric tridiagonal matrix with diagonal `d` (n) and
// sub-diagonal `e` (n - 1). Returns false when the QL iteration did not converge.
bool tridiagonal_eigenvalues(Eigen::VectorXd d, const Eigen::VectorXd& e, Eigen::VectorXd& eigenvalues);

}  // namespace unihm
