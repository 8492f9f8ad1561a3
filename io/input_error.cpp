#include "io/input_error.hpp"

#include <fmt/format.h>

namespace unihm {

static std::string describe(const std::string& file, const std::string& key, const std::string& problem,
                            std::int64_t sample) {
  std::string where = file.empty() ? std::string("<input>") : file;
  if (!key.empty()) where += fmt::format(": key '{}'", key);
  if (sample >= 0) where += fmt::format(", sample {}", sample);
  return where + ": " + problem;
}

InputError::InputError(std::string file, std::string key, std::string problem, std::int64_t sample)
    : std::runtime_error(describe(file, key, problem, sample)),
      file_(std::move(file)),
      key_(std::move(key)),
      sample_(sample) {}

}  // namespace unihm
