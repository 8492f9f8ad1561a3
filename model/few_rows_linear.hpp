#pragma once
// nn::Linear for the sampler's few-row inputs (1-4 rows: one token step, cond + uncond). Eigen's GEMM
// packs the weight block on every call, which for 2 rows costs as much as the product; a matrix-vector
// product per row reads each weight row straight from cache instead (about 3-4x faster measured on
// 2 x 512 x 512). Output columns are split in FIXED blocks for OpenMP, so results never depend on
// the thread count. More rows fall back to Linear::forward.
#include "model/layers.hpp"

namespace unihm {

void few_rows_forward(const nn::Linear& layer, const Eigen::Ref<const RowMatrixF>& x, RowMatrixF& y);

}  // namespace unihm
