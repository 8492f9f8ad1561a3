// Occupancy grids: a .npy of voxels and its JSON sidecar. Input: 2 bytes (little-endian) giving the
// sidecar's length, the sidecar (none when 0), then the .npy.
#include <filesystem>

#include "io/scene_grid_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t json = std::min<std::size_t>(size - 2, data[0] | (data[1] << 8));
  const std::string grid = unihm::fuzz::write_input(data + 2 + json, size - 2 - json, "room.npy");
  const auto sidecar = unihm::fuzz::folder() / "room.json";
  if (json > 0)
    unihm::fuzz::write_input(data + 2, json, "room.json");
  else
    std::filesystem::remove(sidecar);
  unihm::fuzz::refused_only([&] { unihm::load_occupancy_grid(grid); });
  return 0;
}
