#pragma once
// Shared array views for the metric functions: row-major float32 matrices, one sample per row,
// which is how numpy hands embeddings over, so bindings can Map them without copying.
#include <Eigen/Core>

namespace unihm {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowMatrixD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowsF = Eigen::Ref<const RowMatrixF>;

}  // namespace unihm
