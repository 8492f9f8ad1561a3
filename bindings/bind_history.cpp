// Result history per commit: unihm_eval.History (reports/history.hpp).
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <memory>
#include <string>

#include "bindings/bindings.hpp"
#include "io/input_error.hpp"
#include "io/input_limits.hpp"
#include "io/json_text.hpp"
#include "reports/history.hpp"
#include "io/text_file.hpp"

namespace py = pybind11;

namespace unihm::bindings {

namespace {
using json = nlohmann::ordered_json;

py::object nan_or(double v) { return std::isnan(v) ? py::object(py::none()) : py::object(py::float_(v)); }

py::list values_list(const std::vector<double>& values) {
  py::list out;
  for (double v : values) out.append(nan_or(v));
  return out;
}

// results: a dict (as json.load gives) or the path of a results JSON; returns the JSON, a label for
// errors and the sha256 to record (of the file's bytes, or of the dict's compact dump).
std::tuple<json, std::string, std::string> load_results(const py::object& results) {
  if (py::isinstance<py::dict>(results)) {
    std::string text;
    try {
      text = py::module_::import("json").attr("dumps")(results, py::arg("allow_nan") = false).cast<std::string>();
    } catch (const py::error_already_set& e) {
      throw InputError("<results dict>", "", std::string("not JSON-serialisable: ") + e.what());
    }
    return {parse_json_text(text, "<results dict>"), "<results dict>", ""};
  }
  if (py::isinstance<py::str>(results) || py::hasattr(results, "__fspath__")) {
    // as `track add` reads it: size-capped, depth-limited, numbers in double range (io/json_text.hpp)
    const std::string path = py::module_::import("os").attr("fspath")(results).cast<std::string>();
    const std::string bytes = read_input_file(path);
    return {parse_json_text(bytes, path), path, sha256_hex(bytes)};
  }
  throw InputError("", "results", "expected a dict or the path of a results JSON");
}

py::dict decision_dict(const CheckDecision& d) {
  py::dict o;
  o["metric"] = d.metric;
  o["model"] = d.model;
  o["direction"] = d.direction;
  o["unit"] = d.unit;
  o["new_run"] = d.new_run;
  o["ref_run"] = d.ref_run;
  o["new_commit"] = d.new_commit;
  o["ref_commit"] = d.ref_commit;
  o["new_replications"] = d.new_replications;
  o["ref_replications"] = d.ref_replications;
  o["new_mean"] = d.new_mean;
  o["new_ci95"] = d.new_ci95;
  o["ref_mean"] = d.ref_mean;
  o["ref_ci95"] = d.ref_ci95;
  o["difference"] = d.new_mean - d.ref_mean;
  o["worse_by"] = d.worse_by;
  o["threshold"] = d.threshold;
  o["regression"] = d.regression;
  o["improvement"] = d.improvement;
  o["verdict"] = d.verdict;
  o["rule"] = d.rule;
  o["explanation"] = format_check_decision(d);
  return o;
}
}  // namespace

void bind_history(py::module_& m) {
  py::class_<History>(m, "History",
                      "Result history per commit in an SQLite database (the one `unihm-eval track` uses). Every add "
                      "is one transaction. check() compares the newest run with an earlier one: a lower-is-better "
                      "metric regressed when new_mean - ref_mean > ci95_new + ci95_ref (mirrored for "
                      "higher-is-better; closer-to-ground-truth metrics use |value - gt| per replication).")
      .def(py::init([](const std::filesystem::path& path, bool create) {
             return std::make_unique<History>(History::open(path.string(), create));
           }),
           py::arg("path"), py::arg("create") = true,
           "Open the history at path (created when missing and create is True). Raises InputError (a "
           "ValueError) naming the file when it is not a history database.")
      .def(
          "add",
          [](History& h, const py::object& results, const py::object& commit, bool verify_commit,
             const std::string& model) {
            auto [j, source, sha] = load_results(results);
            History::validate_results(j, source, model);
            std::string c;
            if (!commit.is_none()) {
              c = commit.cast<std::string>();
              if (verify_commit) {
                const auto full = git_resolve_commit(c);
                if (!full)
                  throw InputError("", "commit",
                                   "git does not know commit '" + c + "' here; pass verify_commit=False to record it "
                                   "anyway");
                c = *full;
              }
            } else if (j.contains("commit") && j["commit"].is_string() && !j["commit"].get<std::string>().empty()) {
              c = j["commit"].get<std::string>();
            } else {
              const auto head = git_resolve_commit("HEAD");
              if (!head)
                throw InputError(source, "commit", "null, no commit given, and `git rev-parse HEAD` failed here");
              c = *head;
            }
            return h.add(j, c, source, model, sha);
          },
          py::arg("results"), py::arg("commit") = py::none(), py::arg("verify_commit") = true,
          py::arg("model") = "",
          "Record a results JSON (a dict or a path) as a run; returns the run id. commit: given (checked with "
          "`git rev-parse --verify` unless verify_commit=False), else the results' commit, else git HEAD. model: "
          "record only that row (and the ground-truth rows).")
      .def(
          "runs",
          [](const History& h) {
            py::list out;
            for (const auto& r : h.runs()) {
              py::dict d;
              d["id"] = r.id;
              d["commit"] = r.commit;
              d["added_utc"] = r.added_utc;
              d["dataset"] = r.dataset;
              d["tool_version"] = r.tool_version;
              d["results_sha256"] = r.results_sha256;
              d["protocol"] = py::module_::import("json").attr("loads")(r.protocol.dump());
              out.append(d);
            }
            return out;
          },
          "Every run in insertion order: dicts with id, commit, added_utc, dataset, tool_version, results_sha256, "
          "protocol.")
      .def(
          "series",
          [](const History& h, const std::string& metric, const py::object& model) {
            const HistorySeries s = h.series(metric, model.is_none() ? "" : model.cast<std::string>());
            py::list out;
            for (const auto& p : s.points) {
              py::dict d;
              d["run"] = p.run;
              d["commit"] = p.commit;
              d["added_utc"] = p.added_utc;
              d["model"] = s.model;
              d["direction"] = s.direction;
              d["mean"] = nan_or(p.mean);
              d["ci95"] = nan_or(p.ci95);
              d["values"] = values_list(p.values);
              d["gt_mean"] = nan_or(p.gt_mean);
              out.append(d);
            }
            return out;
          },
          py::arg("metric"), py::arg("model") = py::none(),
          "The metric over runs in insertion order (runs that have it for the model): dicts with run, commit, "
          "added_utc, model, direction, mean, ci95, values (per replication), gt_mean. model defaults to the "
          "newest run's first non-ground-truth row.")
      .def(
          "check",
          [](const History& h, const std::string& metric, const std::string& against, const py::object& model) {
            return decision_dict(h.check(metric, model.is_none() ? "" : model.cast<std::string>(), against));
          },
          py::arg("metric"), py::arg("against"), py::arg("model") = py::none(),
          "Compare the newest run with `against` (a commit sha or prefix in the history, or 'previous'). Returns a "
          "dict: regression (bool), improvement, verdict, new_/ref_ mean, ci95, commit, run, difference, worse_by, "
          "threshold, rule, explanation.")
      .def(
          "plot",
          [](const History& h, const std::string& metric, const std::filesystem::path& out, const py::object& model) {
            const std::string path = out.string(), ext = out.extension().string();
            if (ext != ".svg" && ext != ".html" && ext != ".htm") throw InputError(path, "out", "must end in .svg or .html");
            const std::string who = model.is_none() ? "" : model.cast<std::string>();
            write_text_atomically(path, ext == ".svg" ? h.plot_svg(metric, who) : h.plot_html(metric, who));
            return path;
          },
          py::arg("metric"), py::arg("out"), py::arg("model") = py::none(),
          "Write the metric over commits with its 95% CI band to out (.svg, or a self-contained .html); returns "
          "the path.")
      .def(
          "plot_svg",
          [](const History& h, const std::string& metric, const py::object& model) {
            return h.plot_svg(metric, model.is_none() ? "" : model.cast<std::string>());
          },
          py::arg("metric"), py::arg("model") = py::none(), "The plot as an SVG string.")
      .def_property_readonly("path", &History::path);
}

}  // namespace unihm::bindings
