// `unihm-eval report`: results files in, one self-contained HTML report out.
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "reports/history.hpp"
#include "io/input_error.hpp"
#include "reports/html_report.hpp"
#include "io/text_file.hpp"
#include "reports/results_reader.hpp"
#include "reports/sample_gallery.hpp"

namespace unihm::cli {

namespace {
struct ReportCommandOptions {
  std::vector<std::string> results;
  std::string out, title = "unihm-eval report", history, metric = "fid";
  int decimals = 3;
  int samples = 0;  // --samples K: K animated motions per row (the viewer's script joins the page)
};

// The metric over commits from a `track` database, as the report's History section.
void attach_history(const ReportCommandOptions& o, ReportOptions& r) {
  if (o.history.empty()) return;
  r.history_svg = history_plot_svg(o.history, o.metric);
  r.history_caption = o.metric + " over commits (mean and 95% CI band), from " + o.history;
}

int run_report(const ReportCommandOptions& o) {
  ReportOptions r;
  r.title = o.title;
  r.decimals = o.decimals;
  attach_history(o, r);
  const auto files = load_results_files(o.results);
  std::string html = render_html_report(files, r);  // every check happens before anything is written
  if (o.samples < 0) throw InputError("", "--samples", "must be >= 0");
  if (o.samples > 0) html = insert_before_body_end(html, sample_gallery_html(o.results, o.samples));
  write_text_atomically(o.out, html);
  return 0;
}
}  // namespace

void add_report_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<ReportCommandOptions>();
  CLI::App* cmd = app.add_subcommand("report", "Render results files as one self-contained HTML report");
  cmd->footer(
      "Example:\n  unihm-eval report results/*.json --out report.html\n\n"
      "The report is one HTML file with inline CSS and SVG (no external resources, no JavaScript): the table\n"
      "of every metric present (best model value bold, as in `unihm-eval table`), a bar chart per metric with\n"
      "95% CI whiskers, the inputs and the warnings. --history (FID over commits from a history database) is\n"
      "not available in this build yet. Exit codes: 0 success, 2 bad input (nothing is written).");
  cmd->add_option("results", o->results, "results JSON files (unihm-eval score/demo --out)")->required();
  cmd->add_option("--out", o->out, "HTML file to write")->required();
  cmd->add_option("--title", o->title, "page title")->capture_default_str();
  cmd->add_option("--decimals", o->decimals, "decimals of means and CIs (0..9)")->capture_default_str();
  cmd->add_option("--history", o->history, "history database (`unihm-eval track`) to plot a metric over commits");
  cmd->add_option("--metric", o->metric, "metric of the history plot")->capture_default_str();
  cmd->add_option("--samples", o->samples, "animate the first K motions of every row (adds the viewer's JavaScript)");
  cmd->callback([o, &action] { action = [o] { return run_report(*o); }; });
}

}  // namespace unihm::cli
