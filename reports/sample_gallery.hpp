#pragma once
// `report --samples K`: the first K motions of every row of the results files, animated (the viewer
// of reports/motion_view.hpp), one viewer per row under a "Samples" heading. The motion files are
// the ones each results file names (inputs.ground_truth, inputs.models[i].file): a relative path is
// taken from the current folder, else from the results file's folder. Rows scored from in-memory sets
// ("<dict>") have no file and are listed as such.
#include <string>
#include <vector>

namespace unihm {

std::string sample_gallery_html(const std::vector<std::string>& results_paths, int samples);
// `html` with `section` inserted before its closing </body>.
std::string insert_before_body_end(const std::string& html, const std::string& section);

}  // namespace unihm
