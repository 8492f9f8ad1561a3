#pragma once
// The one exception type for bad user input: it names the file, the key and (when known) the sample,
// and the CLI maps it to exit code 2.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace unihm {

class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string key, std::string problem, std::int64_t sample = -1);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  std::int64_t sample() const { return sample_; }

 private:
  std::string file_, key_;
  std::int64_t sample_;
};

}  // namespace unihm
