#include "cli/pdf_print.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "io/input_error.hpp"
#include "io/text_file.hpp"

extern char** environ;

namespace unihm::cli {

namespace {
namespace fs = std::filesystem;

std::string find_chromium() {
  const char* path = std::getenv("PATH");
  const std::string dirs = path ? path : "/usr/bin:/bin";
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    std::size_t start = 0;
    while (start <= dirs.size()) {
      const std::size_t colon = dirs.find(':', start);
      const fs::path candidate = fs::path(dirs.substr(start, colon - start)) / name;
      if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
      if (colon == std::string::npos) break;
      start = colon + 1;
    }
  }
  return "";
}

int run_quietly(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

void write_pdf_from_html(const std::string& html, const std::string& pdf_path) {
  const std::string chromium = find_chromium();
  if (chromium.empty())
    throw InputError(pdf_path, "--out",
                     "a .pdf report needs Chromium (apt-get install chromium) to print the HTML; write .html instead");
  std::error_code ec;
  const fs::path dir = fs::temp_directory_path() / fmt::format("unihm-report-{}", ::getpid());
  fs::create_directories(dir / "profile");
  const fs::path html_file = dir / "report.html", pdf_tmp = dir / "report.pdf";
  write_text_atomically(html_file.string(), html);
  const int rc = run_quietly({chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                              "--disable-component-update", "--disable-sync", "--no-first-run",
                              "--user-data-dir=" + (dir / "profile").string(), "--no-pdf-header-footer",
                              "--print-to-pdf=" + pdf_tmp.string(), "file://" + html_file.string()});
  std::ifstream check(pdf_tmp, std::ios::binary);
  char magic[5] = {};
  check.read(magic, 4);
  const bool ok = rc == 0 && std::string(magic) == "%PDF";
  check.close();
  if (ok) {
    fs::copy_file(pdf_tmp, pdf_path + ".tmp", fs::copy_options::overwrite_existing, ec);
    if (!ec) fs::rename(pdf_path + ".tmp", pdf_path, ec);
  }
  fs::remove_all(dir, ec);
  if (!ok) throw InputError(pdf_path, "--out", fmt::format("Chromium ({}) did not print a PDF (exit {})", chromium, rc));
  if (!fs::exists(pdf_path)) throw InputError(pdf_path, "--out", "cannot write the PDF here");
}

}  // namespace unihm::cli
