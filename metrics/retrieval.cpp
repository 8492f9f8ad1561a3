// R-precision and matching score (docs/protocol.md 1.3, 1.4).
//
// The reference computes, per batch of 32,
//   d1 = -2 * np.dot(T, M.T); d2 = np.sum(np.square(T), axis=1, keepdims=True)
//   d3 = np.sum(np.square(M), axis=1); D = np.sqrt(d1 + d2 + d3)        (all float32)
// then argsorts each row. The kernels below reproduce those float32 operations in the same order
// (a sequential sum of rounded products for the dot, as the reference BLAS does; numpy's pairwise
// sum for the squared norms), so on a numpy linked to the reference BLAS the distances are
// bit-identical, and elsewhere they differ only in the last bits of the dot product.
#include "metrics/retrieval.hpp"

#include <omp.h>
#if defined(__AVX__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "metrics/numpy_float32.hpp"

namespace unihm {
namespace {

// np.sum(np.square(row)): squares rounded to float32 first, then the pairwise sum.
UNIHM_NO_FP_CONTRACT float squared_norm_numpy(const float* row, Eigen::Index n, float* scratch) {
  UNIHM_NO_FP_CONTRACT_BODY
  for (Eigen::Index i = 0; i < n; ++i) scratch[i] = row[i] * row[i];
  return numpy_pairwise_sum(scratch, n);
}

constexpr int kRowTile = 4;
constexpr int kFixedCols = 32;

// out[i][j] = sum_l a[i][l] * bt[l][j] in float32, l ascending, each product rounded before the add
// (the reference BLAS sgemm/sdot order). bt is b transposed (dim x nb, row-major), so the inner loop
// runs over j and vectorises without reassociating any sum.
// Rows of a are read in place (a[i] is row i).
UNIHM_NO_FP_CONTRACT void dot_block(const float* const* a, Eigen::Index na, const float* bt, Eigen::Index nb,
                                    Eigen::Index dim, float* out) {
  UNIHM_NO_FP_CONTRACT_BODY
  Eigen::Index i = 0;
  if (nb == kFixedCols) {
    // The protocol's batch of 32: accumulators live in registers (no aliasing with the inputs).
    for (; i + kRowTile <= na; i += kRowTile) {
      float acc[kRowTile][kFixedCols] = {};
      for (Eigen::Index l = 0; l < dim; ++l) {
        const float* __restrict brow = bt + l * kFixedCols;
        for (int t = 0; t < kRowTile; ++t) {
          const float av = a[i + t][l];
          for (int j = 0; j < kFixedCols; ++j) {
            const float p = av * brow[j];
            acc[t][j] += p;
          }
        }
      }
      for (int t = 0; t < kRowTile; ++t) std::copy(acc[t], acc[t] + kFixedCols, out + (i + t) * nb);
    }
  }
  for (; i + kRowTile <= na; i += kRowTile) {
    float* o = out + i * nb;
    std::fill(o, o + kRowTile * nb, 0.0f);
    for (Eigen::Index l = 0; l < dim; ++l) {
      const float* brow = bt + l * nb;
      for (int t = 0; t < kRowTile; ++t) {
        const float av = a[i + t][l];
        float* ot = o + t * nb;
        for (Eigen::Index j = 0; j < nb; ++j) {
          const float p = av * brow[j];
          ot[j] += p;
        }
      }
    }
  }
  for (; i < na; ++i) {
    float* o = out + i * nb;
    std::fill(o, o + nb, 0.0f);
    for (Eigen::Index l = 0; l < dim; ++l) {
      const float av = a[i][l];
      const float* brow = bt + l * nb;
      for (Eigen::Index j = 0; j < nb; ++j) {
        const float p = av * brow[j];
        o[j] += p;
      }
    }
  }
}

#if defined(__AVX__)
// bt[(l0 + k) * ld + j0 + r] = rows[j0 + r][l0 + k] for r, k < 8: one 8 x 8 tile through registers.
inline void transpose_tile8(const float* const* rows, Eigen::Index j0, Eigen::Index l0, float* bt, Eigen::Index ld) {
  __m256 r[8], t[8];
  for (int k = 0; k < 8; ++k) r[k] = _mm256_loadu_ps(rows[j0 + k] + l0);
  for (int k = 0; k < 8; k += 2) {
    t[k] = _mm256_unpacklo_ps(r[k], r[k + 1]);
    t[k + 1] = _mm256_unpackhi_ps(r[k], r[k + 1]);
  }
  for (int h = 0; h < 8; h += 4) {
    r[h] = _mm256_shuffle_ps(t[h], t[h + 2], _MM_SHUFFLE(1, 0, 1, 0));
    r[h + 1] = _mm256_shuffle_ps(t[h], t[h + 2], _MM_SHUFFLE(3, 2, 3, 2));
    r[h + 2] = _mm256_shuffle_ps(t[h + 1], t[h + 3], _MM_SHUFFLE(1, 0, 1, 0));
    r[h + 3] = _mm256_shuffle_ps(t[h + 1], t[h + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
  for (int k = 0; k < 4; ++k) {
    _mm256_storeu_ps(bt + (l0 + k) * ld + j0, _mm256_permute2f128_ps(r[k], r[k + 4], 0x20));
    _mm256_storeu_ps(bt + (l0 + k + 4) * ld + j0, _mm256_permute2f128_ps(r[k], r[k + 4], 0x31));
  }
}
#endif

// bt (dim x nb, row-major) = the rows b[0..nb) side by side; data movement only, no arithmetic.
void transpose_rows(const float* const* brows, Eigen::Index nb, Eigen::Index dim, float* bt) {
  Eigen::Index j_done = 0, l_done = 0;
#if defined(__AVX__)
  j_done = nb - nb % 8;
  l_done = dim - dim % 8;
  for (Eigen::Index j0 = 0; j0 < j_done; j0 += 8)
    for (Eigen::Index l0 = 0; l0 < l_done; l0 += 8) transpose_tile8(brows, j0, l0, bt, nb);
#endif
  for (Eigen::Index j = 0; j < nb; ++j)  // what the tiles left: the last rows, the last columns
    for (Eigen::Index l = j < j_done ? l_done : 0; l < dim; ++l) bt[l * nb + j] = brows[j][l];
}

// Distance matrix of rows a[0..na) and b[0..nb), as the reference's euclidean_distance_matrix.
// Rows are given as pointers so that a shuffled batch need not be copied first.
void distance_block(const float* const* arows, Eigen::Index na, const float* const* brows, Eigen::Index nb,
                    Eigen::Index dim, float* out, std::vector<float>& scratch) {
  scratch.resize(static_cast<std::size_t>(nb * dim + dim + na + nb));
  float* bt = scratch.data();
  float* sq = bt + nb * dim;
  float* d2 = sq + dim;
  float* d3 = d2 + na;
  for (Eigen::Index i = 0; i < na; ++i) d2[i] = squared_norm_numpy(arows[i], dim, sq);
  for (Eigen::Index j = 0; j < nb; ++j) d3[j] = squared_norm_numpy(brows[j], dim, sq);
  transpose_rows(brows, nb, dim, bt);
  dot_block(arows, na, bt, nb, dim, out);
  for (Eigen::Index i = 0; i < na; ++i) {
    float* o = out + i * nb;
    for (Eigen::Index j = 0; j < nb; ++j) {
      const float d1 = -2.0f * o[j];
      const float s = (d1 + d2[i]) + d3[j];
      o[j] = std::sqrt(s);  // NaN when s < 0, as np.sqrt; no clamp, as the reference
    }
  }
}

// Rank of column i in row `row` of an ascending argsort: entries strictly smaller come first, NaN sorts
// last, and ties go to the true column.
std::int64_t rank_of_diagonal(const float* row, Eigen::Index n, Eigen::Index i) {
  const float dii = row[i];
  std::int64_t rank = 0;
  if (std::isnan(dii)) {
    for (Eigen::Index j = 0; j < n; ++j)
      if (j != i && !std::isnan(row[j])) ++rank;
  } else {
    for (Eigen::Index j = 0; j < n; ++j)
      if (row[j] < dii) ++rank;  // NaN compares false: never ranks before
  }
  return rank;
}

void check_inputs(const ConstRowsF& text, const ConstRowsF& motion, int batch_size, int top_k,
                  const char* who) {
  if (text.rows() != motion.rows() || text.cols() != motion.cols()) {
    std::ostringstream msg;
    msg << who << ": text is " << text.rows() << "x" << text.cols() << " but motion is " << motion.rows()
        << "x" << motion.cols() << "; rows must pair one to one";
    throw std::invalid_argument(msg.str());
  }
  if (batch_size < 1) throw std::invalid_argument(std::string(who) + ": batch_size must be >= 1");
  if (top_k < 1 || top_k > batch_size)
    throw std::invalid_argument(std::string(who) + ": top_k must be in [1, batch_size]");
}

// Shared driver: row_index(r) gives the source row of position r in the (possibly reordered) set.
template <class RowIndex>
RetrievalScores score_batches(const ConstRowsF& text, const ConstRowsF& motion, int batch_size, int top_k,
                              bool nan_to_zero, RowIndex row_index) {
  const Eigen::Index n = text.rows();
  const Eigen::Index dim = text.cols();
  const Eigen::Index nbatches = n / batch_size;  // the last partial batch is dropped
  RetrievalScores scores;
  scores.rows_used = static_cast<std::int64_t>(nbatches) * batch_size;
  scores.r_precision.assign(static_cast<std::size_t>(top_k), 0.0);
  if (nbatches == 0) {
    scores.matching_score = std::nan("");
    for (double& r : scores.r_precision) r = std::nan("");
    return scores;
  }
  // Per-batch results kept separately and reduced in batch order: independent of the thread count.
  std::vector<std::int64_t> hits(static_cast<std::size_t>(nbatches * top_k), 0);
  std::vector<double> diag_sum(static_cast<std::size_t>(nbatches), 0.0);
#pragma omp parallel
  {
    std::vector<float> scratch;
    std::vector<float> dist(static_cast<std::size_t>(batch_size) * batch_size);
    std::vector<const float*> trows(batch_size), mrows(batch_size);
#pragma omp for schedule(static)
    for (Eigen::Index b = 0; b < nbatches; ++b) {
      for (int r = 0; r < batch_size; ++r) {
        const Eigen::Index src = row_index(b * batch_size + r);
        trows[r] = text.data() + src * text.outerStride();
        mrows[r] = motion.data() + src * motion.outerStride();
      }
      distance_block(trows.data(), batch_size, mrows.data(), batch_size, dim, dist.data(), scratch);
      if (nan_to_zero)
        for (float& v : dist) {  // torch.nan_to_num, as MLD applies it
          if (std::isnan(v)) v = 0.0f;
          else if (std::isinf(v)) v = v > 0 ? std::numeric_limits<float>::max() : std::numeric_limits<float>::lowest();
        }
      double dsum = 0;
      for (int i = 0; i < batch_size; ++i) {
        const float* row = dist.data() + static_cast<std::size_t>(i) * batch_size;
        dsum += static_cast<double>(row[i]);
        const std::int64_t rank = rank_of_diagonal(row, batch_size, i);
        for (int k = 0; k < top_k; ++k)
          if (rank <= k) ++hits[static_cast<std::size_t>(b * top_k + k)];
      }
      diag_sum[static_cast<std::size_t>(b)] = dsum;
    }
  }
  double total = 0;
  std::vector<std::int64_t> total_hits(static_cast<std::size_t>(top_k), 0);
  for (Eigen::Index b = 0; b < nbatches; ++b) {
    total += diag_sum[static_cast<std::size_t>(b)];
    for (int k = 0; k < top_k; ++k) total_hits[k] += hits[static_cast<std::size_t>(b * top_k + k)];
  }
  const double rows = static_cast<double>(scores.rows_used);
  for (int k = 0; k < top_k; ++k) scores.r_precision[k] = static_cast<double>(total_hits[k]) / rows;
  scores.matching_score = total / rows;
  return scores;
}

}  // namespace

RetrievalScores retrieval_scores(const ConstRowsF& text, const ConstRowsF& motion, int batch_size, int top_k,
                                 bool nan_to_zero) {
  check_inputs(text, motion, batch_size, top_k, "retrieval_scores");
  return score_batches(text, motion, batch_size, top_k, nan_to_zero, [](Eigen::Index r) { return r; });
}

RetrievalScores retrieval_scores_shuffled(const ConstRowsF& text, const ConstRowsF& motion,
                                          const std::vector<std::int64_t>& permutation, int batch_size,
                                          int top_k) {
  check_inputs(text, motion, batch_size, top_k, "retrieval_scores_shuffled");
  const Eigen::Index n = text.rows();
  if (static_cast<Eigen::Index>(permutation.size()) != n)
    throw std::invalid_argument("retrieval_scores_shuffled: permutation length must equal the row count");
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (std::int64_t p : permutation) {
    if (p < 0 || p >= n || seen[static_cast<std::size_t>(p)])
      throw std::invalid_argument("retrieval_scores_shuffled: not a permutation of 0..N-1");
    seen[static_cast<std::size_t>(p)] = 1;
  }
  return score_batches(text, motion, batch_size, top_k, /*nan_to_zero=*/true,
                       [&permutation](Eigen::Index r) { return static_cast<Eigen::Index>(permutation[r]); });
}

std::vector<double> r_precision(const ConstRowsF& text, const ConstRowsF& motion, int batch_size, int top_k) {
  return retrieval_scores(text, motion, batch_size, top_k).r_precision;
}

double matching_score(const ConstRowsF& text, const ConstRowsF& motion, int batch_size) {
  check_inputs(text, motion, batch_size, 1, "matching_score");
  return retrieval_scores(text, motion, batch_size, 1).matching_score;
}

RowMatrixF euclidean_distance_matrix(const ConstRowsF& a, const ConstRowsF& b) {
  if (a.cols() != b.cols()) throw std::invalid_argument("euclidean_distance_matrix: column counts differ");
  RowMatrixF out(a.rows(), b.rows());
  std::vector<const float*> arows(static_cast<std::size_t>(a.rows())), brows(static_cast<std::size_t>(b.rows()));
  for (Eigen::Index i = 0; i < a.rows(); ++i) arows[i] = a.data() + i * a.outerStride();
  for (Eigen::Index j = 0; j < b.rows(); ++j) brows[j] = b.data() + j * b.outerStride();
  std::vector<float> scratch;
  distance_block(arows.data(), a.rows(), brows.data(), b.rows(), a.cols(), out.data(), scratch);
  return out;
}

}  // namespace unihm
