// SMPL / SMPL-X body model files (.npz): the members read, their shapes, the kinematic tree.
#include "evaluator/physical/body_model.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = unihm::fuzz::write_input(data, size, "SMPLX_NEUTRAL.npz");
  unihm::fuzz::refused_only([&] { unihm::BodyModel::load(path); });
  return 0;
}
