// .npy bytes: the header parser, the size checks and every typed copy.
#include "io/npy.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  unihm::fuzz::folder();  // sets the cap
  unihm::fuzz::refused_only([&] {
    const unihm::NpyArray a = unihm::parse_npy(data, size, "fuzz.npy", "x");
    if (a.is_numeric()) {
      a.to_float32();
      a.to_int64();
    } else {
      a.to_strings();
    }
  });
  return 0;
}
