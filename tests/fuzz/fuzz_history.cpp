// The history database: a fuzzed SQLite file opened and queried as every `track` verb does.
#include <filesystem>

#include "reports/history.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const char* s : {"-wal", "-shm", "-journal"})
    std::filesystem::remove(unihm::fuzz::folder() / (std::string("history.sqlite") + s));
  const std::string path = unihm::fuzz::write_input(data, size, "history.sqlite");
  unihm::fuzz::refused_only([&] {
    const unihm::History h = unihm::History::open(path, false);
    unihm::fuzz::refused_only([&] { h.runs(); });
    unihm::fuzz::refused_only([&] { h.default_model(); });
    for (const char* metric : {"fid", "diversity", "r_precision_top1"}) {
      unihm::fuzz::refused_only([&] { unihm::format_check_decision(h.check(metric, "", "previous")); });
      unihm::fuzz::refused_only([&] { h.check(metric, "", "a"); });
      unihm::fuzz::refused_only([&] { h.plot_svg(metric); });
      unihm::fuzz::refused_only([&] { h.plot_html(metric); });
    }
  });
  return 0;
}
