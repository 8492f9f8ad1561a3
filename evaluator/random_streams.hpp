#pragma once
// The protocol's documented random streams. Each draw is a pure function of
// (seed, consumer, replication, pass, item), so results never depend on the thread count or on the
// order work is done in. Diversity and multimodality pairs use the numpy-compatible stream instead
// (metrics/numpy_random.hpp), because the reference draws those with numpy.
#include <cstdint>
#include <string>
#include <vector>

#include "evaluator/features/feature_extractor.hpp"
#include "io/motion_set.hpp"

namespace unihm {

enum class StreamConsumer : std::uint64_t { crops = 1, captions = 2, physical_bootstrap = 3 };

// 64 uniform bits for one item of one consumer.
std::uint64_t stream_bits(std::uint64_t seed, StreamConsumer consumer, std::uint64_t replication,
                          std::uint64_t pass, std::uint64_t item, std::uint64_t draw);

// Guo et al.'s crop per item (docs/protocol.md 1.7): with probability 1/3 one unit shorter,
// L = unit*floor(T/unit) or unit*(floor(T/unit)-1), then a uniform offset in [0, T-L].
// The shorter option is skipped when it would fall below min_frames.
std::vector<Crop> draw_crops(const std::vector<std::int64_t>& lengths, int unit, int min_frames,
                             std::uint64_t seed, std::uint64_t replication, std::uint64_t pass);

// One caption per item, uniform over its non-empty captions: the index k into set.texts[i], or -1
// when the item has none.
std::vector<std::int64_t> draw_captions(const MotionSet& set, std::uint64_t seed, std::uint64_t replication,
                                        std::uint64_t pass);

}  // namespace unihm
