// numpy's legacy RandomState integer stream (numpy/random/_legacy + distributions.c), re-derived
// from the published algorithm: MT19937 seeded by init_genrand, masked rejection for bounded
// integers, Fisher-Yates from the end for shuffles.
#include "metrics/numpy_random.hpp"

#include <numeric>
#include <stdexcept>

namespace unihm {

// std::mt19937's seed(value) is exactly Matsumoto-Nishimura init_genrand (mt[0] = seed,
// mt[i] = 1812433253 * (mt[i-1] ^ (mt[i-1] >> 30)) + i), which is what np.random.seed(int) calls;
// its output tempering is the reference MT19937's genrand_int32.
NumpyRandomState::NumpyRandomState(std::uint32_t seed) : engine_(seed) {}

std::uint32_t NumpyRandomState::next_uint32() { return static_cast<std::uint32_t>(engine_()); }

std::uint64_t NumpyRandomState::random_interval(std::uint64_t max) {
  if (max == 0) return 0;
  std::uint64_t mask = max;
  mask |= mask >> 1;
  mask |= mask >> 2;
  mask |= mask >> 4;
  mask |= mask >> 8;
  mask |= mask >> 16;
  mask |= mask >> 32;
  std::uint64_t value;
  if (max <= 0xffffffffULL) {
    // 32-bit draws, as numpy does for small ranges.
    while ((value = (next_uint32() & mask)) > max) {
    }
  } else {
    // numpy's legacy next_uint64 for MT19937: high word first, then low word.
    do {
      const std::uint64_t hi = next_uint32();
      const std::uint64_t lo = next_uint32();
      value = ((hi << 32) | lo) & mask;
    } while (value > max);
  }
  return value;
}

std::vector<std::int64_t> NumpyRandomState::permutation(std::int64_t n) {
  if (n < 0) throw std::invalid_argument("permutation: n must be >= 0");
  std::vector<std::int64_t> a(static_cast<std::size_t>(n));
  std::iota(a.begin(), a.end(), std::int64_t{0});
  for (std::int64_t i = n - 1; i >= 1; --i) {
    const auto j = static_cast<std::int64_t>(random_interval(static_cast<std::uint64_t>(i)));
    std::swap(a[static_cast<std::size_t>(i)], a[static_cast<std::size_t>(j)]);
  }
  return a;
}

std::vector<std::int64_t> NumpyRandomState::choice_without_replacement(std::int64_t n, std::int64_t k) {
  if (k < 0 || k > n)
    throw std::invalid_argument("choice without replacement: need 0 <= k <= n (cannot take a larger "
                                "sample than population)");
  // numpy's legacy choice(replace=False, p=None) shuffles the whole population and keeps the head.
  std::vector<std::int64_t> p = permutation(n);
  p.resize(static_cast<std::size_t>(k));
  return p;
}

}  // namespace unihm
