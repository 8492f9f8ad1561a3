// Replay files (the protocol's recorded draws, .npz), asked for every kind of choice.
#include "evaluator/protocol_draws.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = unihm::fuzz::write_input(data, size, "draws.npz");
  unihm::fuzz::refused_only([&] {
    auto draws = unihm::make_replay_draws(path, 2);
    unihm::MotionSet set;
    set.num_motions = 4;
    set.texts.assign(4, {"a", "b"});
    for (int rep = 0; rep < 2; ++rep) {
      unihm::fuzz::refused_only([&] { draws->crops({40, 60, 80, 100}, rep, 1, 4, 40); });
      unihm::fuzz::refused_only([&] { draws->captions(set, rep, 1); });
      unihm::fuzz::refused_only([&] { draws->diversity_pairs(4, 3, rep, 0); });
      unihm::fuzz::refused_only([&] { draws->multimodality_pairs(4, 2, rep, 0); });
    }
  });
  return 0;
}
