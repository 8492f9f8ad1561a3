// Diversity and multimodality (docs/protocol.md 1.2, 1.5).
//
// The reference: first = choice(N, D, replace=False); second = choice(N, D, replace=False);
// dist = linalg.norm(act[first] - act[second], axis=1); dist.mean(). The float32 distances are
// reproduced bit for bit (float32 difference, float32 squares, numpy's pairwise row sum, float32
// sqrt); their mean is taken in double (numpy's is float32, a few 1e-8 relative away).
#include "metrics/diversity.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "metrics/numpy_float32.hpp"

namespace unihm {
namespace {

// np.linalg.norm(x - y) for float32 rows: difference and squares rounded to float32, pairwise sum.
UNIHM_NO_FP_CONTRACT float numpy_distance(const float* x, const float* y, Eigen::Index n, float* scratch) {
  UNIHM_NO_FP_CONTRACT_BODY
  for (Eigen::Index i = 0; i < n; ++i) {
    const float d = x[i] - y[i];
    scratch[i] = d * d;
  }
  return std::sqrt(numpy_pairwise_sum(scratch, n));
}

void check_indices(const std::vector<std::int64_t>& first, const std::vector<std::int64_t>& second,
                   std::int64_t limit, const char* who) {
  if (first.size() != second.size()) {
    std::ostringstream msg;
    msg << who << ": first has " << first.size() << " indices but second has " << second.size();
    throw std::invalid_argument(msg.str());
  }
  if (first.empty()) throw std::invalid_argument(std::string(who) + ": no index pairs");
  for (std::size_t i = 0; i < first.size(); ++i) {
    if (first[i] < 0 || first[i] >= limit || second[i] < 0 || second[i] >= limit) {
      std::ostringstream msg;
      msg << who << ": index pair " << i << " (" << first[i] << ", " << second[i] << ") is outside [0, "
          << limit << ")";
      throw std::invalid_argument(msg.str());
    }
  }
}

}  // namespace

double diversity(const ConstRowsF& activations, const std::vector<std::int64_t>& first,
                 const std::vector<std::int64_t>& second) {
  check_indices(first, second, activations.rows(), "diversity");
  const Eigen::Index dim = activations.cols();
  std::vector<float> scratch(static_cast<std::size_t>(dim));
  double sum = 0;
  for (std::size_t i = 0; i < first.size(); ++i) {
    const float* x = activations.data() + first[i] * activations.outerStride();
    const float* y = activations.data() + second[i] * activations.outerStride();
    sum += static_cast<double>(numpy_distance(x, y, dim, scratch.data()));
  }
  return sum / static_cast<double>(first.size());
}

double diversity(const ConstRowsF& activations, int times, NumpyRandomState& rng) {
  const std::int64_t n = activations.rows();
  if (times < 1) throw std::invalid_argument("diversity: times must be >= 1");
  if (n <= times) {
    std::ostringstream msg;
    msg << "diversity: need more samples than pairs (N = " << n << ", times = " << times
        << "); the reference asserts N > times";
    throw std::invalid_argument(msg.str());
  }
  const std::vector<std::int64_t> first = rng.choice_without_replacement(n, times);
  const std::vector<std::int64_t> second = rng.choice_without_replacement(n, times);
  return diversity(activations, first, second);
}

double multimodality(const ConstRowsF& activations, int repeats, const std::vector<std::int64_t>& first,
                     const std::vector<std::int64_t>& second) {
  if (repeats < 1 || activations.cols() % repeats != 0) {
    std::ostringstream msg;
    msg << "multimodality: " << activations.cols() << " columns are not a multiple of repeats = " << repeats;
    throw std::invalid_argument(msg.str());
  }
  check_indices(first, second, repeats, "multimodality");
  if (activations.rows() < 1) throw std::invalid_argument("multimodality: no texts");
  const Eigen::Index dim = activations.cols() / repeats;
  std::vector<float> scratch(static_cast<std::size_t>(dim));
  double sum = 0;
  for (Eigen::Index s = 0; s < activations.rows(); ++s) {
    const float* base = activations.data() + s * activations.outerStride();
    for (std::size_t i = 0; i < first.size(); ++i)
      sum += static_cast<double>(
          numpy_distance(base + first[i] * dim, base + second[i] * dim, dim, scratch.data()));
  }
  return sum / (static_cast<double>(activations.rows()) * static_cast<double>(first.size()));
}

double multimodality(const ConstRowsF& activations, int repeats, int times, NumpyRandomState& rng) {
  if (times < 1) throw std::invalid_argument("multimodality: times must be >= 1");
  if (repeats <= times) {
    std::ostringstream msg;
    msg << "multimodality: need more generations per text than pairs (R = " << repeats
        << ", times = " << times << "); the reference asserts R > times";
    throw std::invalid_argument(msg.str());
  }
  const std::vector<std::int64_t> first = rng.choice_without_replacement(repeats, times);
  const std::vector<std::int64_t> second = rng.choice_without_replacement(repeats, times);
  return multimodality(activations, repeats, first, second);
}

}  // namespace unihm
