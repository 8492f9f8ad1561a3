#pragma once
// Text outputs (results JSON, tables, reports, plots) are written whole or not at all: to a
// temporary file beside the target, then renamed. Failures are InputErrors naming the path.
#include <string>

namespace unihm {

void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace unihm
