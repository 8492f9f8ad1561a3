// .npz archives through libzip, then the motion-set schema and validation on what they hold.
#include "io/motion_set.hpp"
#include "io/npz.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = unihm::fuzz::write_input(data, size, "set.npz");
  unihm::fuzz::refused_only([&] { unihm::load_npz(path); });
  unihm::fuzz::refused_only([&] { unihm::load_motion_set(path); });
  return 0;
}
