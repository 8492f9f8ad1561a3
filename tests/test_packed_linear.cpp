// [packed_linear]: the evaluator's packed products (evaluator/features/packed_linear) give, for every
// output, exactly the bits of one FMA chain over k in order, so a row's result does not depend on the
// other rows of the batch, on its position, or on the panel/row split.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include "evaluator/features/packed_linear.hpp"

using namespace unihm;

namespace {

RowMatrixF random_matrix(Eigen::Index rows, Eigen::Index cols, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  RowMatrixF m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

// The definition: acc = fma(x[k], w[k], acc) for k = 0 .. K-1, then + bias, then LeakyReLU.
RowMatrixF chain_reference(const RowMatrixF& x, const RowMatrixF& w, const Eigen::RowVectorXf& bias, float slope) {
  RowMatrixF y(x.rows(), w.rows());
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (Eigen::Index c = 0; c < w.rows(); ++c) {
      float acc = 0.0f;
      for (Eigen::Index k = 0; k < x.cols(); ++k) acc = std::fma(x(r, k), w(c, k), acc);
      const float v = acc + bias[c];
      y(r, c) = v > 0.0f ? v : slope * v;
    }
  return y;
}

bool same_bits(const RowMatrixF& a, const RowMatrixF& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

}  // namespace

TEST_CASE("packed products are one FMA chain per output, in k order", "[packed_linear]") {
  for (auto [rows, in, out] : {std::tuple<int, int, int>{13, 300, 100}, {7, 1036, 384}, {1, 512, 64}, {20, 257, 65}}) {
    const RowMatrixF x = random_matrix(rows, in, 1), w = random_matrix(out, in, 2);
    const Eigen::RowVectorXf bias = random_matrix(1, out, 3).row(0);
    const PackedMatrix packed = pack_weights(w);
    RowMatrixF y(rows, out);
    packed_product(x.data(), rows, in, packed, 0, packed.panels(), bias.data(), true, 0.2f, y.data(), out);
    CHECK(same_bits(y, chain_reference(x, w, bias, 0.2f)));
  }
}

TEST_CASE("a packed product's rows do not depend on their batch-mates or the split", "[packed_linear]") {
  const RowMatrixF x = random_matrix(40, 1024, 4), w = random_matrix(384, 1024, 5);
  const PackedMatrix packed = pack_weights(w);
  RowMatrixF all(40, 384);
  packed_product(x.data(), 40, 1024, packed, 0, packed.panels(), nullptr, false, 0.0f, all.data(), 384);
  for (auto [start, count] : {std::pair<int, int>{0, 1}, {3, 5}, {17, 12}, {39, 1}}) {
    RowMatrixF part(count, 384);
    // Panel by panel, as the parallel tasks split it.
    for (Eigen::Index p = 0; p < packed.panels(); ++p)
      packed_product(x.row(start).data(), count, 1024, packed, p, p + 1, nullptr, false, 0.0f, part.data(), 384);
    CHECK(same_bits(part, all.middleRows(start, count)));
  }
}
