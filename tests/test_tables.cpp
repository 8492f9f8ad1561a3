// Results reader, paper tables (Markdown, LaTeX, CSV) and the HTML report [tables].
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/input_error.hpp"
#include "reports/html_report.hpp"
#include "reports/paper_table.hpp"
#include "reports/results_reader.hpp"

using namespace unihm;
using json = nlohmann::ordered_json;

namespace {
const std::filesystem::path kGolden = std::filesystem::path(__FILE__).parent_path() / "golden";

json metric(double mean, double ci, const char* direction) {
  return json{{"direction", direction}, {"unit", ""}, {"values", {mean, mean}}, {"mean", mean}, {"ci95", ci}};
}

json doc(json rows) {
  return json{{"format", "unihm-eval results"}, {"format_version", 1}, {"dataset", "synthetic"},
              {"commit", nullptr},              {"protocol", json::object()}, {"rows", rows},
              {"warnings", json::array()}};
}

json row(const std::string& model, bool gt, json metrics) {
  return json{{"model", model}, {"ground_truth", gt}, {"metrics", metrics}};
}

// A file with ground truth and three models over FID (lower), R@1 (higher), diversity (closer).
json three_models() {
  return doc(json::array({
      row("real", true,
          {{"fid", metric(0.002, 0.0001, "lower")},
           {"r_precision_top1", metric(0.5, 0.003, "higher")},
           {"diversity", metric(9.5, 0.05, "closer_to_gt")}}),
      row("a", false,
          {{"fid", metric(0.4, 0.01, "lower")},
           {"r_precision_top1", metric(0.45, 0.003, "higher")},
           {"diversity", metric(9.9, 0.05, "closer_to_gt")}}),
      row("b", false,
          {{"fid", metric(0.3, 0.01, "lower")},
           {"r_precision_top1", metric(0.40, 0.003, "higher")},
           {"diversity", metric(9.2, 0.05, "closer_to_gt")}}),
      row("c", false, {{"fid", metric(0.9, 0.01, "lower")}, {"r_precision_top1", metric(0.45, 0.003, "higher")}}),
  }));
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The error's message must name the key path.
void require_key_error(const json& d, const std::string& key) {
  try {
    parse_results(d, "r.json");
    FAIL("no InputError for " << key);
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(e.file() == "r.json");
    CHECK(e.key() == key);
    CHECK(std::string(e.what()).find("r.json") != std::string::npos);
  }
}

const TableCell& cell(const PaperTable& t, const std::string& model, const std::string& col) {
  for (const auto& r : t.rows)
    if (r.model == model)
      for (std::size_t j = 0; j < t.columns.size(); ++j)
        if (t.columns[j].name == col) return r.cells[j];
  throw std::runtime_error("no cell " + model + "/" + col);
}
}  // namespace

TEST_CASE("results reader accepts a valid file and keeps its contents", "[tables]") {
  const ResultsFile f = parse_results(three_models(), "r.json");
  REQUIRE(f.rows.size() == 4);
  CHECK(f.dataset == "synthetic");
  CHECK(f.commit.empty());
  CHECK(f.rows[0].ground_truth);
  REQUIRE(f.rows[1].find("fid") != nullptr);
  CHECK(f.rows[1].find("fid")->mean == Approx(0.4));
  CHECK(f.rows[1].find("diversity")->direction == MetricDirection::closer_to_ground_truth);
  CHECK(f.rows[3].find("diversity") == nullptr);
}

TEST_CASE("results reader names the key path of every defect", "[tables]") {
  json d = three_models();
  SECTION("top level") {
    require_key_error(json::array(), "");
    json x = d;
    x.erase("format");
    require_key_error(x, "format");
    x = d;
    x["format"] = "something else";
    require_key_error(x, "format");
    x = d;
    x["format_version"] = 3;
    require_key_error(x, "format_version");
    x = d;
    x["format_version"] = "1";
    require_key_error(x, "format_version");
    x = d;
    x.erase("rows");
    require_key_error(x, "rows");
    x = d;
    x["rows"] = json::object();
    require_key_error(x, "rows");
    x = d;
    x["dataset"] = 3;
    require_key_error(x, "dataset");
    x = d;
    x["warnings"] = json::array({"fine", 4});
    require_key_error(x, "warnings[1]");
    x = d;
    x["protocol"] = "t2m";
    require_key_error(x, "protocol");
  }
  SECTION("rows") {
    json x = d;
    x["rows"][2].erase("model");
    require_key_error(x, "rows[2].model");
    x = d;
    x["rows"][1]["ground_truth"] = "no";
    require_key_error(x, "rows[1].ground_truth");
    x = d;
    x["rows"][3].erase("metrics");
    require_key_error(x, "rows[3].metrics");
    x = d;
    x["rows"][0] = 5;
    require_key_error(x, "rows[0]");
  }
  SECTION("metrics") {
    for (const char* key : {"direction", "unit", "values", "mean", "ci95"}) {
      json x = d;
      x["rows"][2]["metrics"]["fid"].erase(key);
      require_key_error(x, std::string("rows[2].metrics.fid.") + key);
    }
    json x = d;
    x["rows"][2]["metrics"]["fid"]["ci95"] = "0.1";
    require_key_error(x, "rows[2].metrics.fid.ci95");
    x = d;
    x["rows"][2]["metrics"]["fid"]["ci95"] = -0.1;
    require_key_error(x, "rows[2].metrics.fid.ci95");
    x = d;
    x["rows"][1]["metrics"]["diversity"]["direction"] = "closer";
    require_key_error(x, "rows[1].metrics.diversity.direction");
    x = d;
    x["rows"][1]["metrics"]["fid"]["values"] = json::array({1.0, "x"});
    require_key_error(x, "rows[1].metrics.fid.values[1]");
    x = d;
    x["rows"][1]["metrics"]["fid"] = 0.3;
    require_key_error(x, "rows[1].metrics.fid");
  }
}

TEST_CASE("results reader: missing file and text that is not JSON", "[tables]") {
  const auto dir = std::filesystem::temp_directory_path() / "unihm_tables_reader";
  std::filesystem::create_directories(dir);
  CHECK_THROWS_AS(load_results_file((dir / "absent.json").string()), InputError);
  std::ofstream(dir / "bad.json") << "{ not json";
  try {
    load_results_file((dir / "bad.json").string());
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("bad.json") != std::string::npos);
    CHECK(std::string(e.what()).find("not JSON") != std::string::npos);
  }
}

TEST_CASE("paper table marks the best value by direction, never the ground truth", "[tables]") {
  const std::vector<ResultsFile> files{parse_results(three_models(), "r.json")};
  const PaperTable t = build_paper_table(files, TableLayout::t2m, {"fid", "r_precision_top1", "diversity"}, 3);
  REQUIRE(t.rows.size() == 4);
  CHECK(t.rows[0].ground_truth);
  // FID: lower (b); the ground truth's 0.002 is lower still but never marked.
  CHECK(cell(t, "b", "fid").best);
  CHECK_FALSE(cell(t, "a", "fid").best);
  CHECK_FALSE(cell(t, "real", "fid").best);
  // R@1: higher, a and c tie at 0.450 -> both marked.
  CHECK(cell(t, "a", "r_precision_top1").best);
  CHECK(cell(t, "c", "r_precision_top1").best);
  CHECK_FALSE(cell(t, "b", "r_precision_top1").best);
  CHECK_FALSE(cell(t, "real", "r_precision_top1").best);
  // Diversity: closest to ground truth 9.5 -> b (9.2, distance 0.3) beats a (9.9, 0.4); c lacks it.
  CHECK(cell(t, "b", "diversity").best);
  CHECK_FALSE(cell(t, "a", "diversity").best);
  CHECK_FALSE(cell(t, "c", "diversity").present);
  const std::string md = render_markdown(t, 3);
  CHECK(md.find("| c | 0.900±0.010 | **0.450±0.003** | - |") != std::string::npos);
  CHECK(md.find("| real | 0.002±0.000 | 0.500±0.003 | 9.500±0.050 |") != std::string::npos);
}

TEST_CASE("paper table: ties are decided as printed", "[tables]") {
  json d = three_models();
  d["rows"][1]["metrics"]["fid"]["mean"] = 0.30049;  // prints 0.300 like b's 0.3
  const std::vector<ResultsFile> files{parse_results(d, "r.json")};
  PaperTable t = build_paper_table(files, TableLayout::t2m, {"fid"}, 3);
  CHECK(cell(t, "a", "fid").best);
  CHECK(cell(t, "b", "fid").best);
  t = build_paper_table(files, TableLayout::t2m, {"fid"}, 5);
  CHECK_FALSE(cell(t, "a", "fid").best);
  CHECK(cell(t, "b", "fid").best);
  // Diversity equidistant above and below the ground truth: a tie.
  d = three_models();
  d["rows"][1]["metrics"]["diversity"]["mean"] = 9.8;
  const std::vector<ResultsFile> f2{parse_results(d, "r.json")};
  t = build_paper_table(f2, TableLayout::t2m, {"diversity"}, 3);
  CHECK(cell(t, "a", "diversity").best);
  CHECK(cell(t, "b", "diversity").best);
}

TEST_CASE("paper table: closer_to_gt without ground truth marks nothing", "[tables]") {
  json d = three_models();
  d["rows"].erase(0);
  const std::vector<ResultsFile> files{parse_results(d, "r.json")};
  const PaperTable t = build_paper_table(files, TableLayout::t2m, {"fid", "diversity"}, 3);
  CHECK(cell(t, "b", "fid").best);
  for (const auto& r : t.rows) CHECK_FALSE(r.cells[1].best);
}

TEST_CASE("paper table: rows of all files in order, one ground-truth row from the first file with one", "[tables]") {
  json first = doc(json::array({row("m1", false, {{"fid", metric(1.0, 0.1, "lower")}})}));
  json second = doc(json::array({row("gt-2", true, {{"fid", metric(0.01, 0.0, "lower")}}),
                                 row("m2", false, {{"fid", metric(2.0, 0.1, "lower")}})}));
  json third = doc(json::array({row("gt-3", true, {{"fid", metric(0.02, 0.0, "lower")}}),
                                row("m3", false, {{"fid", metric(0.5, 0.1, "lower")}})}));
  const std::vector<ResultsFile> files{parse_results(first, "1.json"), parse_results(second, "2.json"),
                                       parse_results(third, "3.json")};
  const PaperTable t = build_paper_table(files, TableLayout::t2m, {}, 3);
  REQUIRE(t.rows.size() == 4);
  CHECK(t.rows[0].model == "gt-2");
  CHECK(t.rows[1].model == "m1");
  CHECK(t.rows[2].model == "m2");
  CHECK(t.rows[3].model == "m3");
  CHECK(cell(t, "m3", "fid").best);
  CHECK(t.columns.size() == 7);  // the t2m layout, missing columns print "-"
  CHECK_FALSE(cell(t, "m1", "r_precision_top1").present);
}

TEST_CASE("paper table layouts follow the paper's column order", "[tables]") {
  const std::vector<std::string> t2m{"r_precision_top1", "r_precision_top2", "r_precision_top3", "fid",
                                     "matching_score",   "diversity",        "multimodality"};
  CHECK(layout_columns(TableLayout::t2m) == t2m);
  auto hoi = t2m;
  hoi.push_back("collision_object");
  hoi.push_back("contact_ratio");
  CHECK(layout_columns(TableLayout::hoi) == hoi);
  auto scene = hoi;
  scene.push_back("collision_scene");
  CHECK(layout_columns(TableLayout::scene) == scene);
  const std::vector<ResultsFile> files{parse_results(three_models(), "r.json")};
  const PaperTable t = build_paper_table(files, TableLayout::scene, {}, 3);
  CHECK(t.columns[7].direction == MetricDirection::lower);
  CHECK(t.columns[8].direction == MetricDirection::higher);
  CHECK(t.columns[9].direction == MetricDirection::lower);
  CHECK(t.columns[9].label == "Collision_s");
}

TEST_CASE("paper table refuses bad options", "[tables]") {
  const std::vector<ResultsFile> files{parse_results(three_models(), "r.json")};
  auto key_of = [&](auto&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.key();
    }
    return std::string("no error");
  };
  CHECK(key_of([&] { build_paper_table(files, TableLayout::t2m, {"fid", "nonsense"}, 3); }) == "--columns");
  CHECK(key_of([&] { build_paper_table(files, TableLayout::t2m, {"fid", "fid"}, 3); }) == "--columns");
  CHECK(key_of([&] { build_paper_table(files, TableLayout::t2m, {}, -1); }) == "--decimals");
  CHECK(key_of([&] { build_paper_table(files, TableLayout::t2m, {}, 10); }) == "--decimals");
  CHECK(key_of([&] { build_paper_table({}, TableLayout::t2m, {}, 3); }) == "results");
  CHECK(key_of([&] { parse_table_format("html"); }) == "--format");
  CHECK(key_of([&] { parse_table_layout("humanml"); }) == "--layout");
  CHECK(key_of([&] { split_columns("fid,,diversity"); }) == "--columns");
  CHECK(split_columns("fid, diversity") == std::vector<std::string>{"fid", "diversity"});
  // A metric outside the catalog is allowed when a file has it; its direction comes from the file.
  json d = three_models();
  d["rows"][1]["metrics"]["foot_skating"] = metric(0.2, 0.01, "lower");
  d["rows"][2]["metrics"]["foot_skating"] = metric(0.1, 0.01, "lower");
  const std::vector<ResultsFile> f2{parse_results(d, "r.json")};
  const PaperTable t = build_paper_table(f2, TableLayout::t2m, {"foot_skating"}, 3);
  CHECK(t.columns[0].label == "foot_skating");
  CHECK(cell(t, "b", "foot_skating").best);
}

TEST_CASE("LaTeX table uses booktabs, bold best and escapes names", "[tables]") {
  json d = three_models();
  d["rows"][1]["model"] = "a_b & 50%";
  const std::vector<ResultsFile> files{parse_results(d, "r.json")};
  TableOptions o;
  o.format = TableFormat::latex;
  const std::string tex = render_paper_table(files, o);
  for (const char* s : {"\\toprule", "\\midrule", "\\bottomrule", "\\begin{tabular}{lccccccc}", "\\end{tabular}",
                        "\\multicolumn{3}{c}{R-Precision $\\uparrow$}", "\\cmidrule(lr){2-4}",
                        "a\\_b \\& 50\\%", "\\textbf{0.300}$^{\\pm.010}$", "FID $\\downarrow$",
                        "Diversity $\\rightarrow$"})
    CHECK(tex.find(s) != std::string::npos);
  CHECK(tex.find("\\textbf{0.002}") == std::string::npos);  // ground truth never bold
}

TEST_CASE("CSV table: plain mean and ci95 columns", "[tables]") {
  json d = three_models();
  d["rows"][2]["model"] = "b, \"v2\"";
  const std::vector<ResultsFile> files{parse_results(d, "r.json")};
  TableOptions o;
  o.format = TableFormat::csv;
  o.columns = {"fid", "diversity"};
  const std::string csv = render_paper_table(files, o);
  CHECK(csv ==
        "model,ground_truth,fid_mean,fid_ci95,diversity_mean,diversity_ci95\n"
        "real,true,0.002,0.0001,9.5,0.05\n"
        "a,false,0.4,0.01,9.9,0.05\n"
        "\"b, \"\"v2\"\"\",false,0.3,0.01,9.2,0.05\n"
        "c,false,0.9,0.01,,\n");
}

TEST_CASE("golden tables: the fixed results file renders byte for byte", "[tables]") {
  const std::vector<ResultsFile> files{load_results_file((kGolden / "results_fixed.json").string())};
  for (const char* layout : {"t2m", "hoi", "scene"})
    for (const auto& [format, ext] : {std::pair{"markdown", "md"}, std::pair{"latex", "tex"}, std::pair{"csv", "csv"}}) {
      TableOptions o;
      o.format = parse_table_format(format);
      o.layout = parse_table_layout(layout);
      const auto golden = kGolden / (std::string("table_") + layout + "." + ext);
      INFO(golden.string());
      REQUIRE(std::filesystem::exists(golden));
      CHECK(render_paper_table(files, o) == read(golden));
    }
}

TEST_CASE("HTML report is self-contained with the table and one chart per metric", "[tables]") {
  const std::vector<ResultsFile> files{parse_results(three_models(), "r<1>.json")};
  ReportOptions o;
  o.title = "A & B";
  const std::string html = render_html_report(files, o);
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(html.find("<title>A &amp; B</title>") != std::string::npos);
  CHECK(html.find("id=\"results-table\"") != std::string::npos);
  CHECK(html.find("r&lt;1&gt;.json") != std::string::npos);
  std::size_t charts = 0;
  for (std::size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++charts;
  CHECK(charts == 3);  // fid, r_precision_top1, diversity
  CHECK(html.find("class=\"whisker\"") != std::string::npos);
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("http://") == std::string::npos);
  CHECK(html.find("https://") == std::string::npos);
  CHECK(html.find("History") == std::string::npos);
  o.history_svg = "<svg id=\"hist\"></svg>";
  CHECK(render_html_report(files, o).find("<svg id=\"hist\"></svg>") != std::string::npos);
  CHECK(report_columns(files) == std::vector<std::string>{"r_precision_top1", "fid", "diversity"});
}
