#pragma once
// R-precision and matching score over text/motion embedding pairs (docs/protocol.md 1.3, 1.4).
#include <cstdint>
#include <vector>

#include "metrics/matrix_types.hpp"

namespace unihm {

struct RetrievalScores {
  std::vector<double> r_precision;  // top_k entries: R@1 .. R@top_k, pooled over kept rows
  double matching_score = 0;        // mean of the diagonal distances over kept rows
  std::int64_t rows_used = 0;       // batch_size x full batches (the partial batch is dropped)
};

// Row i of text pairs with row i of motion. Consecutive batches of batch_size; float32 expanded
// distances sqrt(|t|^2 + |m|^2 - 2 t.m) without clamping. nan_to_zero replaces NaN distances by 0
// (MLD/MotionGPT do; T2M, MDM, T2M-GPT, MoMask do not).
RetrievalScores retrieval_scores(const ConstRowsF& text, const ConstRowsF& motion, int batch_size = 32,
                                 int top_k = 3, bool nan_to_zero = false);

// MLD/MotionGPT variant: rows are first reordered by `permutation` (row r of the reordered set is
// row permutation[r]), then cut into batches; NaN distances become 0 as MLD does.
RetrievalScores retrieval_scores_shuffled(const ConstRowsF& text, const ConstRowsF& motion,
                                          const std::vector<std::int64_t>& permutation,
                                          int batch_size = 32, int top_k = 3);

// Convenience views of retrieval_scores.
std::vector<double> r_precision(const ConstRowsF& text, const ConstRowsF& motion, int batch_size = 32,
                                int top_k = 3);
double matching_score(const ConstRowsF& text, const ConstRowsF& motion, int batch_size = 32);

// Float32 expanded Euclidean distance matrix (rows of a x rows of b), as the reference computes it.
RowMatrixF euclidean_distance_matrix(const ConstRowsF& a, const ConstRowsF& b);

}  // namespace unihm
