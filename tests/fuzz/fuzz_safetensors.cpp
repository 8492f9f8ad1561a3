// safetensors files: the header, the offsets, every tensor's conversion.
#include "model/safetensors.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = unihm::fuzz::write_input(data, size, "weights.safetensors");
  unihm::fuzz::refused_only_or<unihm::WeightFileError>([&] {
    const auto file = unihm::SafetensorsFile::open(path);
    for (const auto& name : file.names()) {
      const auto& info = file.info(name);
      if (info.dtype == unihm::SafeDType::I32 || info.dtype == unihm::SafeDType::I64)
        file.to_int64(name);
      else
        file.to_float32(name);
    }
  });
  return 0;
}
