#pragma once
// numpy's legacy RandomState stream (MT19937 + Fisher-Yates), so that index draws match
// `np.random.seed(s); np.random.choice(n, k, replace=False)` exactly (docs/protocol.md 1.2).
#include <cstdint>
#include <random>
#include <vector>

namespace unihm {

class NumpyRandomState {
 public:
  explicit NumpyRandomState(std::uint32_t seed);  // init_genrand(seed), as np.random.seed(seed)
  std::uint32_t next_uint32();
  // Uniform integer in [0, max] by masked rejection, as numpy's random_interval.
  std::uint64_t random_interval(std::uint64_t max);
  // np.random.permutation(n).
  std::vector<std::int64_t> permutation(std::int64_t n);
  // np.random.choice(n, k, replace=False): the first k entries of permutation(n).
  std::vector<std::int64_t> choice_without_replacement(std::int64_t n, std::int64_t k);

 private:
  std::mt19937 engine_;  // std::mt19937's seeding and tempering are numpy's init_genrand and output
};

}  // namespace unihm
