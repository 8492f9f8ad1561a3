#include "reports/sample_gallery.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/input_error.hpp"
#include "io/motion_set.hpp"
#include "reports/html_report.hpp"
#include "reports/motion_view.hpp"

namespace unihm {

namespace {
namespace fs = std::filesystem;

struct RowFile {
  std::string label, file;
};

std::vector<RowFile> row_files(const std::string& results_path) {
  std::ifstream in(results_path);
  const auto doc = nlohmann::json::parse(in, nullptr, false);
  if (doc.is_discarded() || !doc.contains("rows") || !doc.contains("inputs"))
    throw InputError(results_path, "inputs", "not a results file with 'rows' and 'inputs'");
  std::vector<RowFile> out;
  const auto& rows = doc["rows"];
  const auto& models = doc["inputs"].value("models", nlohmann::json::array());
  std::size_t model = 0;
  for (const auto& row : rows) {
    const bool gt = row.value("ground_truth", false);
    std::string file;
    if (gt && doc["inputs"]["ground_truth"].is_string()) file = doc["inputs"]["ground_truth"];
    if (!gt && model < models.size() && models[model]["file"].is_string()) file = models[model]["file"];
    if (!gt) ++model;
    out.push_back({row.value("model", std::string("?")), file});
  }
  return out;
}

std::string resolve(const std::string& file, const std::string& results_path) {
  if (fs::path(file).is_absolute() || fs::exists(file)) return file;
  const fs::path beside = fs::path(results_path).parent_path() / file;
  return fs::exists(beside) ? beside.string() : file;
}
}  // namespace

std::string sample_gallery_html(const std::vector<std::string>& results_paths, int samples) {
  std::string out = "<section class=\"samples\">\n<h2>Samples</h2>\n";
  int viewer = 0;
  for (const auto& path : results_paths)
    for (const auto& row : row_files(path)) {
      out += fmt::format("<h3>{}</h3>\n", html_escape(row.label));
      if (row.file.empty() || row.file.front() == '<') {
        out += "<p>scored from memory: no motion file to show</p>\n";
        continue;
      }
      const std::string file = resolve(row.file, path);
      const MotionSet set = load_motion_set(file);
      const fs::path beside = fs::path(file).parent_path();
      const ViewAssets assets{(beside / "objects").string(), (beside / "scenes").string()};
      std::vector<ViewedMotion> motions;
      for (std::int64_t i = 0; i < std::min<std::int64_t>(samples, set.num_motions); ++i)
        motions.push_back(viewed_motion(set, i, fmt::format("#{}", i), assets));
      out += motion_view_fragment(motions, fmt::format("samples-{}", viewer++));
    }
  return out + "</section>\n";
}

std::string insert_before_body_end(const std::string& html, const std::string& section) {
  const auto at = html.rfind("</body>");
  if (at == std::string::npos) return html + section;
  return html.substr(0, at) + section + html.substr(at);
}

}  // namespace unihm
