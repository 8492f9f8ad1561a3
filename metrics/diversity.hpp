#pragma once
// Diversity and multimodality (docs/protocol.md 1.2, 1.5).
#include <cstdint>
#include <vector>

#include "metrics/matrix_types.hpp"
#include "metrics/numpy_random.hpp"

namespace unihm {

// Mean L2 distance between rows first[i] and second[i]. Throws std::invalid_argument on mismatched
// or out-of-range indices.
double diversity(const ConstRowsF& activations, const std::vector<std::int64_t>& first,
                 const std::vector<std::int64_t>& second);
// Draws first then second with choice_without_replacement(N, times); requires N > times as the
// reference asserts (std::invalid_argument otherwise).
double diversity(const ConstRowsF& activations, int times, NumpyRandomState& rng);

// activations: S texts x (R generations * D) row-major, i.e. a numpy (S, R, D) array viewed as 2-D.
// Mean over texts and pairs of |act[s, first[i]] - act[s, second[i]]|.
double multimodality(const ConstRowsF& activations, int repeats, const std::vector<std::int64_t>& first,
                     const std::vector<std::int64_t>& second);
// Draws first then second with choice_without_replacement(R, times); requires R > times.
double multimodality(const ConstRowsF& activations, int repeats, int times, NumpyRandomState& rng);

}  // namespace unihm
