// Matrix-vector products per row for few-row Linear layers (see few_rows_linear.hpp).
#include "model/few_rows_linear.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace unihm {

namespace {
constexpr Eigen::Index kMaxRows = 4;
constexpr Eigen::Index kBlock = 64;        // output columns per task, never thread-dependent
// Multiply-adds below which one thread does it all. On an idle machine a fork/join costs a few
// microseconds, so even the denoiser's 2 x 512 x 512 products gain from 2 threads (0.33 -> 0.17 s
// per sample, measured); on an oversubscribed machine spinning barriers make any split slow.
constexpr double kParallelWork = 2.0e5;
}  // namespace

void few_rows_forward(const nn::Linear& l, const Eigen::Ref<const RowMatrixF>& x, RowMatrixF& y) {
  if (x.rows() > kMaxRows) {
    l.forward(x, y);
    return;
  }
  if (x.cols() != l.weight.cols())
    throw std::invalid_argument("Linear: input has " + std::to_string(x.cols()) + " columns, expected " +
                                std::to_string(l.weight.cols()));
  const Eigen::Index rows = x.rows(), out = l.weight.rows();
  y.resize(rows, out);
  const int blocks = static_cast<int>((out + kBlock - 1) / kBlock);
  const bool parallel = static_cast<double>(rows) * out * l.weight.cols() >= kParallelWork;
#pragma omp parallel for schedule(static) if (parallel)
  for (int b = 0; b < blocks; ++b) {
    const Eigen::Index c0 = static_cast<Eigen::Index>(b) * kBlock, n = std::min(kBlock, out - c0);
    const auto w = l.weight.middleRows(c0, n);
    for (Eigen::Index r = 0; r < rows; ++r) {
      auto dst = y.row(r).segment(c0, n);
      dst.noalias() = (w * x.row(r).transpose()).transpose();
      if (l.bias.size() > 0) dst += l.bias.segment(c0, n);
    }
  }
}

}  // namespace unihm
