// [few_rows]: few-row Linear products (model/few_rows_linear) from float32 and from 16-bit stored
// weights (F16, BF16) against a double-precision x W^T + b of the same weight values, and their
// thread-count independence.
#include <catch2/catch.hpp>

#include <omp.h>

#include <cstring>
#include <random>

#include "model/few_rows_linear.hpp"
#include "model/safetensors.hpp"

using namespace unihm;

namespace {

std::uint16_t float_to_bf16(float f) {  // round to nearest even (the values here are finite)
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return static_cast<std::uint16_t>((u + 0x7FFFu + ((u >> 16) & 1u)) >> 16);
}

// A (out, in) layer whose float32 weights are exactly the 16-bit values it also keeps.
nn::Linear random_layer(int in, int out, nn::HalfFormat format, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 0.3f);
  nn::Linear l;
  l.weight.resize(out, in);
  l.bias.resize(out);
  for (int i = 0; i < out; ++i) l.bias[i] = normal(rng);
  if (format != nn::HalfFormat::none) l.weight_half.resize(static_cast<std::size_t>(out) * in);
  l.half_format = format;
  for (int o = 0; o < out; ++o)
    for (int c = 0; c < in; ++c) {
      float w = normal(rng);
      const std::size_t at = static_cast<std::size_t>(o) * in + c;
      if (format == nn::HalfFormat::f16) {
        l.weight_half[at] = float_to_half(w);
        w = half_to_float(l.weight_half[at]);
      } else if (format == nn::HalfFormat::bf16) {
        l.weight_half[at] = float_to_bf16(w);
        w = bf16_to_float(l.weight_half[at]);
      }
      l.weight(o, c) = w;
    }
  return l;
}

}  // namespace

TEST_CASE("few-row products equal x W^T + b for float32, F16 and BF16 weights", "[few_rows]") {
  const auto format = GENERATE(nn::HalfFormat::none, nn::HalfFormat::f16, nn::HalfFormat::bf16);
  const int in = GENERATE(7, 77, 512);  // tails of 7, 13 and none past 16-wide steps
  const int rows = GENERATE(1, 2, 4);
  const nn::Linear l = random_layer(in, 203, format, 11u + static_cast<std::uint32_t>(in));
  std::mt19937 rng(5);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  RowMatrixF x(rows, in);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = normal(rng);
  RowMatrixF y;
  few_rows_forward(l, x, y);
  REQUIRE(y.rows() == rows);
  REQUIRE(y.cols() == 203);
  const Eigen::MatrixXd want =
      (x.cast<double>() * l.weight.cast<double>().transpose()).rowwise() + l.bias.cast<double>();
  const double scale = std::sqrt(static_cast<double>(in));  // |y| ~ 0.3 sqrt(in): float rounding grows with it
  CHECK((y.cast<double>() - want).cwiseAbs().maxCoeff() < 2e-6 * scale);
  CHECK(want.cwiseAbs().maxCoeff() > 0.5);  // not a near-zero output
}

TEST_CASE("few-row 16-bit products do not depend on the thread count", "[few_rows]") {
  const auto format = GENERATE(nn::HalfFormat::f16, nn::HalfFormat::bf16);
  const nn::Linear l = random_layer(512, 1536, format, 3);  // large enough to run in parallel
  RowMatrixF x = RowMatrixF::Random(2, 512);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  RowMatrixF one, two;
  few_rows_forward(l, x, one);
  omp_set_num_threads(2);
  few_rows_forward(l, x, two);
  omp_set_num_threads(before);
  CHECK(one == two);
}

TEST_CASE("few_rows_share: each thread's columns in one region give few_rows_forward's bits", "[few_rows]") {
  const auto format = GENERATE(nn::HalfFormat::none, nn::HalfFormat::f16);
  const int rows = GENERATE(1, 2, 3);
  const nn::Linear l = random_layer(77, 203, format, 9);  // 4 blocks of 64 columns, the last partial
  RowMatrixF x = RowMatrixF::Random(rows, 77);
  RowMatrixF want;
  few_rows_forward(l, x, want);
  for (int threads = 1; threads <= 5; ++threads) {  // more threads than blocks too: some own none
    RowMatrixF y = RowMatrixF::Constant(rows, 203, -7.0f);
    Eigen::Index covered = 0;
    for (int t = 0; t < threads; ++t) {  // the threads' shares, one after another
      const auto [c0, c1] = few_rows_columns(l, t, threads);
      CHECK(c0 == covered);  // contiguous, in order
      covered = c1;
      few_rows_share(l, x, y, t, threads);
    }
    CHECK(covered == 203);
    CHECK(y == want);
  }
}

#if defined(__AVX512F__)
TEST_CASE("AVX-512 builds read the 16-bit weights themselves", "[few_rows]") {
  nn::Linear l = random_layer(64, 32, nn::HalfFormat::bf16, 8);
  RowMatrixF x = RowMatrixF::Random(2, 64), from_bits;
  few_rows_forward(l, x, from_bits);
  l.weight.setZero();  // breaks the mirror on purpose: a float32 read would now give the bias alone
  RowMatrixF again;
  few_rows_forward(l, x, again);
  CHECK(again == from_bits);
  CHECK((again.rowwise() - l.bias).cwiseAbs().maxCoeff() > 0.1);
}
#endif
