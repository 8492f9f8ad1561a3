#include "evaluator/text_file.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "evaluator/input_error.hpp"

namespace unihm {

void write_text_atomically(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path tmp = path + ".tmp" + std::to_string(static_cast<long>(getpid()));  // one per writer
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(path, "", "cannot open for writing");
    out << text;
    if (!out.flush()) {
      out.close();
      fs::remove(tmp);
      throw InputError(path, "", "write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp);
    throw InputError(path, "", "cannot move the finished file into place: " + ec.message());
  }
}

}  // namespace unihm
