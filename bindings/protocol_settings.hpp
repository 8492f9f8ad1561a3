#pragma once
// The protocol keywords score() and Evaluator.compute() share, as ProtocolSettings.
#include <cstdint>
#include <string>

#include "evaluator/protocol.hpp"

namespace unihm::bindings {

inline ProtocolSettings protocol_settings(int replications, std::uint32_t seed, int batch_size, int diversity_times,
                                          int multimodality_times, bool random_crops, std::int64_t max_generated,
                                          const std::string& driver) {
  ProtocolSettings s;
  s.replications = replications;
  s.seed = seed;
  s.batch_size = batch_size;
  s.diversity_times = diversity_times;
  s.multimodality_times = multimodality_times;
  s.random_crops = random_crops;
  s.max_generated = max_generated;
  apply_driver_preset(driver, s);
  return s;
}

}  // namespace unihm::bindings
