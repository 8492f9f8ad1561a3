#include <catch2/catch.hpp>

#include <cmath>

#include "io/input_error.hpp"
#include "metrics/confidence.hpp"

TEST_CASE("confidence_interval uses the population std", "[confidence]") {
  // values 1..4: mean 2.5, population variance 1.25
  auto ci = unihm::confidence_interval({1.0, 2.0, 3.0, 4.0});
  CHECK(ci.mean == Approx(2.5));
  CHECK(ci.ci95 == Approx(1.96 * std::sqrt(1.25) / 2.0).epsilon(1e-12));
  auto one = unihm::confidence_interval({7.0});
  CHECK(one.mean == 7.0);
  CHECK(one.ci95 == 0.0);
}

TEST_CASE("InputError names file, key and sample", "[errors]") {
  unihm::InputError e("gen.npz", "joints", "NaN at frame 3", 12);
  CHECK(std::string(e.what()) == "gen.npz: key 'joints', sample 12: NaN at frame 3");
  CHECK(e.sample() == 12);
}
