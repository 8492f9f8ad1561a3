#pragma once
// One body for the OBJ and PLY harnesses: the extension picks the reader.
#include "io/mesh_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

inline int fuzz_mesh(const std::uint8_t* data, std::size_t size, const char* name) {
  const std::string path = unihm::fuzz::write_input(data, size, name);
  unihm::fuzz::refused_only([&] { unihm::load_mesh(path); });
  return 0;
}
