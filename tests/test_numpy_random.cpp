#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

#include "metrics/numpy_random.hpp"

using unihm::NumpyRandomState;

TEST_CASE("std::mt19937 is the reference MT19937", "[numpy_random]") {
  std::mt19937 engine;  // default seed 5489
  CHECK(engine() == 3499211612u);
  NumpyRandomState rng(5489);
  CHECK(rng.next_uint32() == 3499211612u);
}

TEST_CASE("choice and permutation reproduce numpy's legacy stream", "[numpy_random]") {
  // Values printed by numpy 1.24: np.random.seed(s); np.random.choice / permutation.
  {
    NumpyRandomState rng(0);
    CHECK(rng.choice_without_replacement(10, 3) == std::vector<std::int64_t>{2, 8, 4});
  }
  {
    NumpyRandomState rng(0);
    CHECK(rng.permutation(10) == std::vector<std::int64_t>{2, 8, 4, 9, 1, 6, 7, 3, 0, 5});
  }
  {
    NumpyRandomState rng(10107);  // MoMask's seed; two draws as in calculate_diversity
    CHECK(rng.choice_without_replacement(4640, 5) == std::vector<std::int64_t>{3678, 3863, 2136, 3530, 3445});
    CHECK(rng.choice_without_replacement(4640, 5) == std::vector<std::int64_t>{3782, 25, 3170, 498, 3094});
  }
}

TEST_CASE("random_interval uses 64-bit draws above 2^32 as numpy does", "[numpy_random]") {
  // np.random.RandomState(1234).randint(0, max + 1, dtype=np.int64), the legacy masked path.
  NumpyRandomState big(1234);
  CHECK(big.random_interval(1ULL << 40) == 878802328948ULL);
  CHECK(big.random_interval(1ULL << 40) == 656147994617ULL);
  CHECK(big.random_interval(1ULL << 40) == 617876871857ULL);
  NumpyRandomState mid(1234);
  CHECK(mid.random_interval(1ULL << 33) == 2629000564ULL);
  CHECK(mid.random_interval(1ULL << 33) == 3312965625ULL);
  CHECK(mid.random_interval(1ULL << 33) == 682106748ULL);
}

TEST_CASE("random_interval stays in range and max 0 consumes nothing", "[numpy_random]") {
  NumpyRandomState a(7), b(7);
  CHECK(a.random_interval(0) == 0);
  CHECK(a.next_uint32() == b.next_uint32());  // no draw was taken for max = 0
  for (std::uint64_t max : {1ULL, 2ULL, 5ULL, 31ULL, 32ULL, 1000ULL, 0xffffffffULL, 0x100000000ULL}) {
    for (int i = 0; i < 200; ++i) REQUIRE(a.random_interval(max) <= max);
  }
}

TEST_CASE("choice without replacement is the head of the permutation", "[numpy_random]") {
  for (std::uint32_t seed : {0u, 1u, 10u, 1234u, 4294967295u}) {
    NumpyRandomState a(seed), b(seed);
    const auto perm = a.permutation(301);
    const auto head = b.choice_without_replacement(301, 100);
    REQUIRE(head.size() == 100);
    CHECK(std::equal(head.begin(), head.end(), perm.begin()));
    auto sorted = perm;
    std::sort(sorted.begin(), sorted.end());
    for (std::int64_t i = 0; i < 301; ++i) REQUIRE(sorted[static_cast<std::size_t>(i)] == i);
  }
}

TEST_CASE("choice rejects a sample larger than the population", "[numpy_random]") {
  NumpyRandomState rng(1);
  CHECK_THROWS_AS(rng.choice_without_replacement(10, 11), std::invalid_argument);
  CHECK_THROWS_AS(rng.choice_without_replacement(10, -1), std::invalid_argument);
  CHECK(rng.choice_without_replacement(10, 10).size() == 10);
  CHECK(rng.permutation(0).empty());
  CHECK(rng.permutation(1) == std::vector<std::int64_t>{0});
}
