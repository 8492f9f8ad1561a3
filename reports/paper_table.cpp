#include "reports/paper_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "io/input_error.hpp"

namespace unihm {

namespace {
using D = MetricDirection;

bool finite(double x) { return std::isfinite(x); }

// The value as printed at `decimals`, read back: marks compare what the reader sees.
double printed(double x, int decimals) { return std::stod(fmt::format("{:.{}f}", x, decimals)); }

std::string fixed(double x, int decimals) { return fixed_decimals(x, decimals); }

// LaTeX superscript CI in the paper's style: ".003" for values below 1, "1.234" otherwise.
std::string latex_ci(double ci, int decimals) {
  std::string s = fixed(ci, decimals);
  if (s.size() > 1 && s[0] == '0' && s[1] == '.') s.erase(0, 1);
  return s;
}

std::string latex_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '\\': out += "\\textbackslash{}"; break;
      case '&': case '%': case '$': case '#': case '_': case '{': case '}': out += '\\'; out += c; break;
      case '~': out += "\\textasciitilde{}"; break;
      case '^': out += "\\textasciicircum{}"; break;
      case '\n': case '\r': out += ' '; break;
      default: out += c;
    }
  }
  return out;
}

std::string markdown_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '*' || c == '\\') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string latex_arrow(D d) {
  switch (d) {
    case D::lower: return "$\\downarrow$";
    case D::higher: return "$\\uparrow$";
    case D::closer_to_ground_truth: return "$\\rightarrow$";
  }
  return "";
}

const TableColumn* known_column(const std::string& name) {
  for (const auto& c : table_column_catalog())
    if (c.name == name) return &c;
  return nullptr;
}

// The file's direction for `name` (first row that has it), if any.
const ResultMetric* first_metric(const std::vector<ResultsFile>& files, const std::string& name) {
  for (const auto& f : files)
    for (const auto& r : f.rows)
      if (const ResultMetric* m = r.find(name)) return m;
  return nullptr;
}

TableColumn resolve_column(const std::vector<ResultsFile>& files, const std::string& name, bool user_given) {
  TableColumn col;
  if (const TableColumn* k = known_column(name)) {
    col = *k;
  } else {
    const MetricInfo* info = nullptr;
    for (const auto& m : metric_catalog())
      if (m.name == name) info = &m;
    const ResultMetric* seen = first_metric(files, name);
    if (!info && !seen) {
      std::string known;
      for (const auto& c : table_column_catalog()) known += (known.empty() ? "" : ", ") + c.name;
      throw InputError("", user_given ? "--columns" : "columns",
                       fmt::format("unknown metric '{}': not a table column ({}) and in no results file", name, known));
    }
    col.name = name;
    col.label = info ? info->label : name;
    col.latex_label = latex_escape(col.label);
    col.direction = info ? info->direction : seen->direction;
  }
  // The results file is the contract: its direction wins over the built-in one.
  if (const ResultMetric* seen = first_metric(files, name)) col.direction = seen->direction;
  return col;
}

// The evaluator the table names, and with mixed files a note per distinct evaluator on every row.
void label_evaluators(PaperTable& t, const Comparison& c) {
  t.evaluator = c.evaluator_names.empty() ? "" : c.evaluator_names[0];
  if (!c.mixed) return;
  t.evaluator = "mixed evaluators and protocols (see the notes)";
  for (auto& row : t.rows) {
    const std::string note = c.evaluator_names[row.file] + " (" + c.file_labels[row.file] + ")";
    auto it = std::find(t.notes.begin(), t.notes.end(), note);
    if (it == t.notes.end()) it = t.notes.insert(t.notes.end(), note);
    row.note = static_cast<int>(it - t.notes.begin()) + 1;
  }
}

std::string header_label(const TableColumn& c) {
  return (c.group.empty() ? c.label : c.group + " " + c.label) + " " + direction_arrow(c.direction);
}
}  // namespace

const std::vector<TableColumn>& table_column_catalog() {
  static const std::vector<TableColumn> columns = {
      {"r_precision_top1", "Top-1", "Top-1", "R-Precision", D::higher},
      {"r_precision_top2", "Top-2", "Top-2", "R-Precision", D::higher},
      {"r_precision_top3", "Top-3", "Top-3", "R-Precision", D::higher},
      {"fid", "FID", "FID", "", D::lower},
      {"matching_score", "MMD", "MMD", "", D::lower},
      {"diversity", "Diversity", "Diversity", "", D::closer_to_ground_truth},
      {"multimodality", "MModality", "MModality", "", D::higher},
      {"collision_object", "Collision", "Collision", "", D::lower},
      {"contact_ratio", "Contact", "Contact", "", D::higher},
      {"collision_scene", "Collision_s", "Collision$_s$", "", D::lower},
  };
  return columns;
}

std::vector<std::string> layout_columns(TableLayout layout) {
  std::vector<std::string> cols = {"r_precision_top1", "r_precision_top2", "r_precision_top3", "fid",
                                   "matching_score",   "diversity",        "multimodality"};
  if (layout == TableLayout::hoi || layout == TableLayout::scene) {
    cols.push_back("collision_object");
    cols.push_back("contact_ratio");
  }
  if (layout == TableLayout::scene) cols.push_back("collision_scene");
  return cols;
}

TableFormat parse_table_format(const std::string& text, const std::string& key) {
  if (text == "markdown" || text == "md") return TableFormat::markdown;
  if (text == "latex" || text == "tex") return TableFormat::latex;
  if (text == "csv") return TableFormat::csv;
  throw InputError("", key, fmt::format("'{}' is not a table format (markdown, latex or csv)", text));
}

TableLayout parse_table_layout(const std::string& text, const std::string& key) {
  if (text == "t2m") return TableLayout::t2m;
  if (text == "hoi") return TableLayout::hoi;
  if (text == "scene") return TableLayout::scene;
  throw InputError("", key, fmt::format("'{}' is not a table layout (t2m, hoi or scene)", text));
}

std::string layout_name(TableLayout layout) {
  switch (layout) {
    case TableLayout::t2m: return "t2m";
    case TableLayout::hoi: return "hoi";
    case TableLayout::scene: return "scene";
  }
  return "";
}

std::string direction_arrow(MetricDirection d) {
  switch (d) {
    case D::lower: return "↓";
    case D::higher: return "↑";
    case D::closer_to_ground_truth: return "→";
  }
  return "";
}

std::vector<std::string> split_columns(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string name = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    if (name.empty()) throw InputError("", "--columns", fmt::format("empty column name in '{}'", text));
    out.push_back(name);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string fixed_decimals(double x, int decimals) {
  std::string s = fmt::format("{:.{}f}", x, decimals);
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);  // "-0.000" reads as a sign
  return s;
}

PaperTable build_paper_table(const std::vector<ResultsFile>& files, TableLayout layout,
                             const std::vector<std::string>& columns, int decimals, const Comparison* comparison) {
  if (decimals < 0 || decimals > 9)
    throw InputError("", "--decimals", fmt::format("{} is outside 0..9", decimals));
  if (files.empty()) throw InputError("", "results", "no results files given");
  PaperTable table;
  const bool user_given = !columns.empty();
  std::set<std::string> seen;
  for (const auto& name : user_given ? columns : layout_columns(layout)) {
    if (name.empty()) throw InputError("", "--columns", "empty column name");
    if (!seen.insert(name).second) throw InputError("", "--columns", fmt::format("'{}' is listed twice", name));
    table.columns.push_back(resolve_column(files, name, user_given));
  }

  const Comparison compared = comparison ? *comparison : compare_results(files, false);
  std::map<std::string, std::set<std::size_t>> files_of_name;
  for (std::size_t fi = 0; fi < files.size(); ++fi)
    for (const auto& r : files[fi].rows) files_of_name[r.model].insert(fi);
  auto make_row = [&](const ResultRow& r, std::size_t fi) {
    const bool repeated = files_of_name[r.model].size() > 1 && (!r.ground_truth || compared.per_file_ground_truth);
    TableRow row{repeated ? r.model + " (" + compared.file_labels[fi] + ")" : r.model, files[fi].source,
                 r.ground_truth, {}, fi, 0};
    for (const auto& c : table.columns) {
      TableCell cell;
      if (const ResultMetric* m = r.find(c.name); m && finite(m->mean)) {
        cell.present = true;
        cell.mean = m->mean;
        cell.ci_known = finite(m->ci95);
        cell.ci95 = cell.ci_known ? m->ci95 : 0.0;
      }
      row.cells.push_back(cell);
    }
    return row;
  };
  bool have_gt = false;
  for (std::size_t fi = 0; fi < files.size(); ++fi)
    for (const auto& r : files[fi].rows)
      if (r.ground_truth && (!have_gt || compared.per_file_ground_truth)) {
        table.rows.push_back(make_row(r, fi));
        have_gt = true;
        break;
      }
  for (std::size_t fi = 0; fi < files.size(); ++fi)
    for (const auto& r : files[fi].rows)
      if (!r.ground_truth) table.rows.push_back(make_row(r, fi));
  label_evaluators(table, compared);

  // Marks: compare printed values; a quarter of the last printed digit separates ties from others.
  const double tol = 0.25 * std::pow(10.0, -decimals);
  auto gt_of = [&](const TableRow& row) -> const TableRow* {  // the ground truth a row is judged against
    for (const auto& g : table.rows)
      if (g.ground_truth && (!compared.per_file_ground_truth || g.file == row.file)) return &g;
    return nullptr;
  };
  for (std::size_t j = 0; j < table.columns.size(); ++j) {
    const D dir = table.columns[j].direction;
    auto score = [&](const TableRow& row, double& out) {  // lower is better; false when it cannot be judged
      const double v = printed(row.cells[j].mean, decimals);
      if (dir != D::closer_to_ground_truth) return out = dir == D::lower ? v : -v, true;
      const TableRow* gt = gt_of(row);
      if (!gt || !gt->cells[j].present) return false;
      return out = std::fabs(v - printed(gt->cells[j].mean, decimals)), true;
    };
    bool any = false;
    double best = 0, s = 0;
    for (const auto& row : table.rows)
      if (!row.ground_truth && row.cells[j].present && score(row, s)) {
        if (!any || s < best) best = s;
        any = true;
      }
    if (!any) continue;
    for (auto& row : table.rows)
      if (!row.ground_truth && row.cells[j].present && score(row, s) && s <= best + tol) row.cells[j].best = true;
  }
  return table;
}

std::string plain_cell(const TableCell& cell, int decimals) {
  if (!cell.present) return "-";
  return fixed(cell.mean, decimals) + "±" + (cell.ci_known ? fixed(cell.ci95, decimals) : "n/a");
}

std::string render_markdown(const PaperTable& t, int decimals) {
  std::string out = t.evaluator.empty() ? "" : "Evaluator: " + markdown_escape(t.evaluator) + "\n\n";
  out += "| Model |";
  for (const auto& c : t.columns) out += " " + markdown_escape(header_label(c)) + " |";
  out += "\n| :--- |";
  for (std::size_t j = 0; j < t.columns.size(); ++j) out += " ---: |";
  out += '\n';
  for (const auto& r : t.rows) {
    out += "| " + markdown_escape(r.model) + (r.note ? fmt::format(" [{}]", r.note) : "") + " |";
    for (const auto& cell : r.cells) {
      const std::string text = plain_cell(cell, decimals);
      out += " " + (cell.best ? "**" + text + "**" : text) + " |";
    }
    out += '\n';
  }
  for (std::size_t k = 0; k < t.notes.size(); ++k) out += fmt::format("{}[{}] {}\n", k ? "" : "\n", k + 1, markdown_escape(t.notes[k]));
  return out;
}

std::string render_latex(const PaperTable& t, int decimals, bool fit) {
  std::string out = fit ? "% unihm-eval table; needs \\usepackage{booktabs} and \\usepackage{graphicx}\n"
                        : "% unihm-eval table; needs \\usepackage{booktabs}\n";
  if (!t.evaluator.empty()) out += "% evaluator: " + t.evaluator + "\n";
  if (fit) out += "\\noindent{\\small\\setlength{\\tabcolsep}{3pt}\\resizebox{\\linewidth}{!}{%\n";
  out += "\\begin{tabular}{l" + std::string(t.columns.size(), 'c') + "}\n\\toprule\n";
  // Group header row (R-Precision over Top-1..3) when adjacent columns share a group.
  bool grouped = false;
  for (std::size_t j = 0; j + 1 < t.columns.size(); ++j)
    if (!t.columns[j].group.empty() && t.columns[j].group == t.columns[j + 1].group) grouped = true;
  std::vector<bool> in_group(t.columns.size(), false);
  if (grouped) {
    std::string line, rules;
    for (std::size_t j = 0; j < t.columns.size();) {
      std::size_t k = j + 1;
      while (k < t.columns.size() && !t.columns[j].group.empty() && t.columns[k].group == t.columns[j].group &&
             t.columns[k].direction == t.columns[j].direction)
        ++k;
      if (k - j > 1) {
        line += fmt::format(" & \\multicolumn{{{}}}{{c}}{{{} {}}}", k - j, latex_escape(t.columns[j].group),
                            latex_arrow(t.columns[j].direction));
        rules += fmt::format("\\cmidrule(lr){{{}-{}}}", j + 2, k + 1);
        for (std::size_t i = j; i < k; ++i) in_group[i] = true;
      } else {
        line += " &";
      }
      j = k;
    }
    out += line.substr(1) + " \\\\\n" + rules + "\n";
  }
  out += "Model";
  for (std::size_t j = 0; j < t.columns.size(); ++j) {
    const auto& c = t.columns[j];
    if (in_group[j]) {
      out += " & " + c.latex_label;
    } else {
      const std::string label = c.group.empty() ? c.latex_label : latex_escape(c.group) + " " + c.latex_label;
      out += " & " + label + " " + latex_arrow(c.direction);
    }
  }
  out += " \\\\\n\\midrule\n";
  for (const auto& r : t.rows) {
    out += latex_escape(r.model) + (r.note ? fmt::format("$^{{{}}}$", r.note) : "");
    for (const auto& cell : r.cells) {
      if (!cell.present) {
        out += " & -";
        continue;
      }
      const std::string mean = fixed(cell.mean, decimals);
      const std::string ci = cell.ci_known ? latex_ci(cell.ci95, decimals) : "\\mathrm{n/a}";
      out += " & " + (cell.best ? "\\textbf{" + mean + "}" : mean) + "$^{\\pm" + ci + "}$";
    }
    out += " \\\\\n";
    if (r.ground_truth && &r != &t.rows.back()) out += "\\midrule\n";
  }
  out += "\\bottomrule\n\\end{tabular}\n";
  if (fit) out += "}}\n";
  for (std::size_t k = 0; k < t.notes.size(); ++k)
    out += fmt::format("\\par{{\\footnotesize $^{{{}}}$ {}}}\n", k + 1, latex_escape(t.notes[k]));
  return out;
}

std::string render_csv(const PaperTable& t) {
  std::string out = "model,ground_truth";
  for (const auto& c : t.columns) out += "," + csv_field(c.name + "_mean") + "," + csv_field(c.name + "_ci95");
  out += '\n';
  for (const auto& r : t.rows) {
    out += csv_field(r.model) + (r.ground_truth ? ",true" : ",false");
    for (const auto& cell : r.cells)
      out += !cell.present ? std::string(",,") : cell.ci_known ? fmt::format(",{},{}", cell.mean, cell.ci95)
                                                               : fmt::format(",{},", cell.mean);
    out += '\n';
  }
  return out;
}

std::string render_paper_table(const std::vector<ResultsFile>& files, const TableOptions& o) {
  const Comparison compared = compare_results(files, o.allow_mixed);
  const PaperTable t = build_paper_table(files, o.layout, o.columns, o.decimals, &compared);
  switch (o.format) {
    case TableFormat::markdown: return render_markdown(t, o.decimals);
    case TableFormat::latex: return render_latex(t, o.decimals, o.latex_fit);
    case TableFormat::csv: return render_csv(t);
  }
  return "";
}

}  // namespace unihm
