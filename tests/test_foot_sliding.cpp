// CHOIS foot sliding on hand-made trajectories, and the floor estimate from static toes.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>

#include "metrics/foot_sliding.hpp"

using unihm::RowMatrixF;

namespace {

// T frames with every joint 1 m up, except the left toe (10) at height h sliding dx per frame in x.
RowMatrixF sliding_toe(int frames, float floor, float h, float dx) {
  RowMatrixF j = RowMatrixF::Zero(frames, 66);
  for (int f = 0; f < frames; ++f) {
    for (int k = 0; k < 22; ++k) j(f, 3 * k + 1) = 1.0f;
    j(f, 30) = dx * static_cast<float>(f);
    j(f, 31) = floor + h;
  }
  return j;
}

}  // namespace

TEST_CASE("a toe 2 cm up sliding 1 cm per frame", "[foot_sliding]") {
  const int t = 30;
  const RowMatrixF j = sliding_toe(t, 0.0f, 0.02f, 0.01f);
  unihm::FootSlidingOptions o;
  o.estimate_floor = false;
  // 29 displacements of 0.01 m weighted (2 - 2^(0.02/0.04)), / T * 1000, then / 4 joints.
  const double want = 29 * 0.01 * (2 - std::sqrt(2.0)) / t * 1000 / 4;
  CHECK(unihm::foot_sliding(j, o) == Approx(want).epsilon(1e-5));
  // A toe above H = 4 cm does not count.
  CHECK(unihm::foot_sliding(sliding_toe(t, 0.0f, 0.05f, 0.01f), o) == 0);
  // The vertical displacement does not count, only x/z.
  RowMatrixF lift = sliding_toe(t, 0.0f, 0.02f, 0.0f);
  for (int f = 0; f < t; ++f) lift(f, 31) = 0.01f + 0.0005f * static_cast<float>(f % 2);
  CHECK(unihm::foot_sliding(lift, o) == 0);
}

TEST_CASE("the floor comes from static toe heights", "[foot_sliding]") {
  // The right toe (11) rests at y = 0.3 for all frames: static, one cluster, floor 0.3. The sliding
  // left toe moves 1 cm per frame (> 5 mm: not static), 2 cm above that floor.
  RowMatrixF j = sliding_toe(40, 0.3f, 0.02f, 0.01f);
  for (int f = 0; f < 40; ++f) j(f, 34) = 0.3f;
  CHECK(unihm::floor_height_from_toes(j) == Approx(0.3).epsilon(1e-6));
  const double want = 39 * 0.01 * (2 - std::sqrt(2.0)) / 40 * 1000 / 4;
  CHECK(unihm::foot_sliding(j) == Approx(want).epsilon(1e-4));
  // z-up data (CHOIS's own frame): the same trajectory with y and z swapped.
  RowMatrixF z = j;
  for (int k = 0; k < 22; ++k) z.col(3 * k + 1).swap(z.col(3 * k + 2));
  unihm::FootSlidingOptions up_z;
  up_z.up_axis = 2;
  CHECK(unihm::foot_sliding(z, up_z) == Approx(want).epsilon(1e-4));
}

TEST_CASE("foot sliding edge cases and errors", "[foot_sliding]") {
  CHECK(unihm::foot_sliding(sliding_toe(1, 0, 0.01f, 0.01f)) == 0);
  RowMatrixF moving = sliding_toe(10, 0, 0.01f, 0.5f);
  moving.col(33) = moving.col(30);  // both toes move 0.5 m per frame: nothing static, floor 0
  CHECK(unihm::floor_height_from_toes(moving) == 0);
  CHECK_THROWS_AS(unihm::foot_sliding(RowMatrixF::Zero(4, 65)), std::invalid_argument);
}
