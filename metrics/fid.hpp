#pragma once
// Frechet Inception Distance between two sets of embeddings (docs/protocol.md 1.1).
#include <string>

#include "metrics/matrix_types.hpp"

namespace unihm {

// Mean in float32 (rows summed in order in float32, then divided by N, as numpy does on axis 0) and
// the unbiased (N-1) covariance in float64. With no more rows than columns the covariance is singular
// (rank <= N - 1) and the centred float64 rows are kept as well (sigma = centred^T centred / (N - 1)):
// the trace term is then the nuclear norm of an N2 x N1 product, far cheaper than factoring sigma.
struct GaussianStats {
  Eigen::VectorXf mu;
  Eigen::MatrixXd sigma;
  Eigen::MatrixXd centred;  // (N, D) when N <= D, else empty
};

GaussianStats gaussian_stats(const ConstRowsF& activations);

// What frechet_distance had to do to return a finite number; empty when nothing.
struct FrechetDiagnostics {
  bool regularized = false;  // 1e-6 was added to both diagonals after a non-finite first attempt
  double clamped_negative_eigenvalues = 0;  // sum of |lambda| of negative eigenvalues set to 0
  std::string warning;
};

// |mu1 - mu2|^2 (float32 dot) + tr(S1) + tr(S2) - 2 tr(sqrtm(S1 S2)), with the trace term taken as
// the sum of sqrt(eigenvalues) of the symmetric PSD matrix S1^(1/2) S2 S1^(1/2). Throws
// std::invalid_argument on NaN/inf input or mismatched sizes.
double frechet_distance(const Eigen::VectorXf& mu1, const Eigen::MatrixXd& sigma1,
                        const Eigen::VectorXf& mu2, const Eigen::MatrixXd& sigma2,
                        FrechetDiagnostics* diagnostics = nullptr);

// The same distance from two sets' statistics; where a side carries its centred rows, tr sqrtm(S1 S2)
// is the sum of singular values of H2^T H1 with that side's H = centred^T / sqrt(N - 1).
double frechet_distance(const GaussianStats& first, const GaussianStats& second,
                        FrechetDiagnostics* diagnostics = nullptr);

// fid(gt, gen) = frechet_distance(stats(gt), stats(gen)); gt first, as the reference calls it.
double fid(const ConstRowsF& gt, const ConstRowsF& gen, FrechetDiagnostics* diagnostics = nullptr);

}  // namespace unihm
