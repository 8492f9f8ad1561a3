#pragma once
// `report --out x.pdf`: the HTML report printed to PDF by headless Chromium (no shell; a private
// profile folder, no network services), or refused when Chromium is not installed.
#include <string>

namespace unihm::cli {

// Writes `html` to a temporary file, prints it to `pdf_path` (atomically: a temporary beside it, then
// renamed). InputError when Chromium is missing or fails.
void write_pdf_from_html(const std::string& html, const std::string& pdf_path);

}  // namespace unihm::cli
