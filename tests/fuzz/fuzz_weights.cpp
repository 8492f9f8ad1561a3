// The weight loaders past the safetensors header: the input is a header (JSON), and the file gets
// as many zero data bytes as its offsets ask for (up to 32 MiB), so the header passes and the
// loaders meet tensors that disagree with what they expect (names, ranks, widths, metadata).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <vector>

#include "evaluator/features/t2m_evaluator.hpp"
#include "model/safetensors.hpp"
#include "model/unihm_model.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {
std::uint64_t data_bytes(const std::uint8_t* data, std::size_t size) {
  const auto header = nlohmann::json::parse(data, data + size, nullptr, false);
  std::uint64_t end = 0;
  if (!header.is_object()) return 0;
  for (const auto& [name, t] : header.items())
    if (t.is_object() && t.contains("data_offsets") && t["data_offsets"].is_array() && t["data_offsets"].size() == 2 &&
        t["data_offsets"][1].is_number_unsigned())
      end = std::max(end, t["data_offsets"][1].get<std::uint64_t>());
  return std::min<std::uint64_t>(end, std::uint64_t{32} << 20);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> file(8);
  for (int b = 0; b < 8; ++b) file[b] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(size) >> (8 * b));
  file.insert(file.end(), data, data + size);
  file.resize(file.size() + data_bytes(data, size), 0);
  const std::string path = unihm::fuzz::write_input(file.data(), file.size(), "model.safetensors");
  unihm::fuzz::refused_only_or<unihm::WeightFileError>([&] { unihm::T2MEvaluator::load(path); });
  unihm::fuzz::refused_only_or<unihm::WeightFileError>([&] { unihm::UniHMModel::load(path); });
  return 0;
}
