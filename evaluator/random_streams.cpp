#include "evaluator/random_streams.hpp"

namespace unihm {

namespace {
// splitmix64's finaliser: a strong 64-bit mix, cheap enough to call per item.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Uniform integer in [0, n) from 64 bits (multiply-high; the bias is below 2^-40 for n < 2^24).
std::uint64_t below(std::uint64_t bits, std::uint64_t n) {
  return static_cast<std::uint64_t>((static_cast<unsigned __int128>(bits) * n) >> 64);
}
}  // namespace

std::uint64_t stream_bits(std::uint64_t seed, StreamConsumer consumer, std::uint64_t replication,
                          std::uint64_t pass, std::uint64_t item, std::uint64_t draw) {
  std::uint64_t h = mix(seed);
  for (std::uint64_t part : {static_cast<std::uint64_t>(consumer), replication, pass, item, draw})
    h = mix(h ^ part);
  return h;
}

std::vector<Crop> draw_crops(const std::vector<std::int64_t>& lengths, int unit, int min_frames,
                             std::uint64_t seed, std::uint64_t replication, std::uint64_t pass) {
  std::vector<Crop> crops(lengths.size());
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    const std::int64_t t = lengths[i];
    std::int64_t len = unit * (t / unit);
    const bool shorter = below(stream_bits(seed, StreamConsumer::crops, replication, pass, i, 0), 3) == 0;
    if (shorter && len - unit >= min_frames) len -= unit;
    const std::uint64_t offsets = static_cast<std::uint64_t>(t - len + 1);
    const auto start = below(stream_bits(seed, StreamConsumer::crops, replication, pass, i, 1), offsets);
    crops[i] = {static_cast<std::int64_t>(start), len};
  }
  return crops;
}

std::vector<std::int64_t> draw_captions(const MotionSet& set, std::uint64_t seed, std::uint64_t replication,
                                        std::uint64_t pass) {
  std::vector<std::int64_t> out(static_cast<std::size_t>(set.num_motions), -1);
  if (set.texts.empty()) return out;
  for (std::int64_t i = 0; i < set.num_motions; ++i) {
    std::vector<std::int64_t> options;
    for (std::size_t k = 0; k < set.texts[i].size(); ++k)
      if (!set.texts[i][k].empty()) options.push_back(static_cast<std::int64_t>(k));
    if (options.empty()) continue;
    out[i] = options[below(stream_bits(seed, StreamConsumer::captions, replication, pass, i, 0), options.size())];
  }
  return out;
}

}  // namespace unihm
