#include "reports/comparability.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "evaluator/provenance.hpp"
#include "io/input_error.hpp"

namespace unihm {

namespace {
using json = nlohmann::ordered_json;

json field(const json& p, const char* key) { return p.contains(key) ? p.at(key) : json(nullptr); }

// Version 1 named only the feature kind and the evaluator path.
json v1_evaluator(const json& p) {
  const json features = field(p, "features");
  const std::string f = features.is_string() ? features.get<std::string>() : "";
  const json file = field(p, "evaluator_file");
  std::string kind = f;
  if (f == "t2m_evaluator")
    kind = file.is_string() && file.get<std::string>().find("synthetic_t2m_evaluator") != std::string::npos
               ? "embedded_synthetic"
               : "guo_et_al";
  return json{{"kind", kind}, {"sha256", field(p, "evaluator_sha256")}, {"feature_width", nullptr},
              {"normalisation_sha256", nullptr}};
}

void differences(const json& a, const json& b, const std::string& prefix, std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      differences(it.value(), b.contains(it.key()) ? b.at(it.key()) : json(nullptr), prefix + it.key() + ".", out);
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) out.push_back(prefix + it.key());
    return;
  }
  if (a != b) out.push_back(prefix.substr(0, prefix.size() - 1));
}

json at_path(const json& j, const std::string& dotted) {
  const json* cur = &j;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    const std::string key = dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!cur->is_object() || !cur->contains(key)) return nullptr;
    cur = &cur->at(key);
    if (dot == std::string::npos) return *cur;
    start = dot + 1;
  }
}

std::string describe(const json& a, const json& b, const std::vector<std::string>& fields) {
  std::string out;
  for (const auto& f : fields)
    out += fmt::format("{}{} ({} vs {})", out.empty() ? "" : ", ", f, at_path(a, f).dump(), at_path(b, f).dump());
  return out;
}

std::string file_label(const std::string& source) { return std::filesystem::path(source).stem().string(); }
}  // namespace

nlohmann::ordered_json fingerprint_of_protocol(const nlohmann::ordered_json& p) {
  if (p.contains("fingerprint") && p.at("fingerprint").is_object()) return p.at("fingerprint");
  return json{{"evaluator", v1_evaluator(p)},
              {"driver", field(p, "driver")},
              {"random_crops", field(p, "random_crops")},
              {"crop_unit", field(p, "crop_unit")},
              {"batch_size", field(p, "batch_size")},
              {"replications", field(p, "replications")},
              {"seed_policy", "numpy legacy streams seeded once"},  // version 1 had no replay record
              {"max_generated", field(p, "max_generated")},
              {"ground_truth_sha256", nullptr}};
}

std::string evaluator_name_of_protocol(const nlohmann::ordered_json& p) {
  const json e = fingerprint_of_protocol(p).at("evaluator");
  const std::string kind = e.value("kind", std::string());
  const std::string sha = e.contains("sha256") && e.at("sha256").is_string() ? e.at("sha256").get<std::string>() : "";
  if (kind == "guo_et_al" && sha.empty()) return "Guo et al. evaluator (sha256 not recorded)";
  return evaluator_display_name(kind, sha);
}

std::vector<std::string> fingerprint_differences(const nlohmann::ordered_json& a, const nlohmann::ordered_json& b) {
  std::vector<std::string> out;
  differences(a, b, "", out);
  return out;
}

Comparison compare_results(const std::vector<ResultsFile>& files, bool allow_mixed, const std::string& flag) {
  Comparison c;
  if (files.empty()) return c;
  const json first = fingerprint_of_protocol(files[0].protocol);
  for (const auto& f : files) {
    const json fp = fingerprint_of_protocol(f.protocol);
    c.evaluator_names.push_back(evaluator_name_of_protocol(f.protocol));
    c.file_labels.push_back(file_label(f.source));
    const auto diff = fingerprint_differences(first, fp);
    if (diff.empty()) continue;
    if (!allow_mixed)
      throw InputError(f.source, "protocol.fingerprint",
                       fmt::format("not comparable: {} and {} differ in {}; pass {} to put them side by side anyway "
                                   "(each row is then marked with its evaluator)",
                                   files[0].source, f.source, describe(first, fp, diff), flag));
    // Ground-truth rows measured another way (or on another set) only compare with their own file's rows.
    c.mixed = c.per_file_ground_truth = true;
  }
  return c;
}

void require_same_fingerprint(const nlohmann::ordered_json& pa, const std::string& what_a,
                              const nlohmann::ordered_json& pb, const std::string& what_b, const std::string& flag) {
  const json a = fingerprint_of_protocol(pa), b = fingerprint_of_protocol(pb);
  const auto diff = fingerprint_differences(a, b);
  if (diff.empty()) return;
  throw InputError(what_a, "protocol.fingerprint",
                   fmt::format("not comparable: {} and {} differ in {}; pass {} to compare them anyway", what_b, what_a,
                               describe(b, a, diff), flag));
}

}  // namespace unihm
