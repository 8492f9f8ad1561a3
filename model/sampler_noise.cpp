// The counter-based Gaussian stream of the sampler (see sampler_noise.hpp).
#include "model/sampler_noise.hpp"

#include <cmath>

namespace unihm {

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

NoiseStream::NoiseStream(std::uint64_t seed, std::uint64_t sample, NoisePurpose purpose, std::uint32_t index) {
  const std::uint64_t tag = (static_cast<std::uint64_t>(purpose) << 32) | index;
  key_ = splitmix64(splitmix64(splitmix64(seed) ^ sample) ^ tag);
}

double NoiseStream::uniform(std::uint64_t counter) const {
  return static_cast<double>(word(counter) >> 11) * 0x1.0p-53;
}

void NoiseStream::gaussian(float* out, int n) const {
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  for (int i = 0; 2 * i < n; ++i) {
    const double u1 = 1.0 - uniform(2 * static_cast<std::uint64_t>(i));  // (0, 1]: log is finite
    const double u2 = uniform(2 * static_cast<std::uint64_t>(i) + 1);
    const double r = std::sqrt(-2.0 * std::log(u1));
    out[2 * i] = static_cast<float>(r * std::cos(kTwoPi * u2));
    if (2 * i + 1 < n) out[2 * i + 1] = static_cast<float>(r * std::sin(kTwoPi * u2));
  }
}

}  // namespace unihm
