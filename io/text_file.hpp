#pragma once
// Text outputs (results JSON, tables, reports, plots) are written whole or not at all: to a
// temporary file beside the target, then renamed. Failures are InputErrors naming the path.
#include <string>

namespace unihm {

void write_text_atomically(const std::string& path, const std::string& text);

// Fails early (InputError naming `key`) when the folder `path` would be written into does not exist,
// so a long run does not end in an unwritable output. "" (no output asked) passes.
void check_output_folder(const std::string& path, const std::string& key = "--out");

}  // namespace unihm
