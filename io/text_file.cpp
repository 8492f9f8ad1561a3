#include "io/text_file.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "io/input_error.hpp"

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

void check_output_folder(const std::string& path, const std::string& key) {
  namespace fs = std::filesystem;
  if (path.empty()) return;
  std::error_code ec;
  const fs::path parent = fs::absolute(path, ec).parent_path();
  if (ec || !fs::is_directory(parent, ec))
    throw InputError(path, key, "the output folder " + parent.string() + " does not exist (create it first)");
}

}  // namespace unihm
