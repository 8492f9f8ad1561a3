// PLY meshes: ascii and both binary encodings, element and list counts.
#include "tests/fuzz/fuzz_mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return fuzz_mesh(data, size, "object.ply");
}
