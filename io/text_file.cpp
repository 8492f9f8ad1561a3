#include "io/text_file.hpp"

#include <filesystem>

#include "io/input_error.hpp"
#include "io/temp_file.hpp"

namespace unihm {

void write_text_atomically(const std::string& path, const std::string& text) {
  write_file_atomically(path, text.data(), text.size());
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
