// Results JSON as the table, report and track verbs read it.
#include "io/json_text.hpp"
#include "reports/history.hpp"
#include "reports/results_reader.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = unihm::fuzz::write_input(data, size, "results.json");
  unihm::fuzz::refused_only([&] { unihm::load_results_file(path); });
  unihm::fuzz::refused_only([&] {
    const std::string text(reinterpret_cast<const char*>(data), size);
    unihm::History::validate_results(unihm::parse_ordered_json_text(text, path), path, "mine");
  });
  return 0;
}
