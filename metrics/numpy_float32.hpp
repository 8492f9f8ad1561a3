#pragma once
// What it takes to reproduce numpy's float32 bits: its pairwise summation, and no FMA contraction
// (GCC contracts a*b+c into an FMA under -march=native; numpy and the reference BLAS round the
// product first), so the few kernels that must match numpy opt out with these markers.
#include <Eigen/Core>

#if defined(__clang__)
#define UNIHM_NO_FP_CONTRACT
#define UNIHM_NO_FP_CONTRACT_BODY _Pragma("clang fp contract(off)")
#elif defined(__GNUC__)
#define UNIHM_NO_FP_CONTRACT __attribute__((optimize("fp-contract=off")))
#define UNIHM_NO_FP_CONTRACT_BODY
#else
#define UNIHM_NO_FP_CONTRACT
#define UNIHM_NO_FP_CONTRACT_BODY
#endif

namespace unihm {

// numpy's pairwise summation of a contiguous float32 run (block 128, eight accumulators), which is
// what np.sum(x, axis=-1) does on each C-contiguous row.
float numpy_pairwise_sum(const float* a, Eigen::Index n);

}  // namespace unihm
