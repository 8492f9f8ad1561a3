#include "evaluator/protocol.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "evaluator/input_error.hpp"
#include "evaluator/metric_catalog.hpp"
#include "evaluator/random_streams.hpp"
#include "metrics/diversity.hpp"
#include "metrics/fid.hpp"
#include "metrics/retrieval.hpp"

namespace unihm {

const MetricSeries* ScoredRow::find(const std::string& name) const {
  for (const auto& m : metrics)
    if (m.name == name) return &m;
  return nullptr;
}

namespace {

constexpr int kTopK = 3;

// Repeated generations regrouped so that row s holds prompt s's R embeddings side by side.
struct MultimodalityLayout {
  std::int64_t prompts = 0, repeats = 0;
  std::vector<std::int64_t> order;  // motion indices, prompt-major
};

struct Row {
  std::string label;
  bool ground_truth = false;
  const MotionSet* motions = nullptr;
  const MotionSet* mm_motions = nullptr;
  MultimodalityLayout mm_layout;
  int diversity_times = 0;  // 0: not computed
  std::map<std::string, std::vector<double>> values;
  bool warned_fid = false;
};

std::string set_label(const MotionSet& set, const std::string& fallback) {
  return set.source.empty() ? fallback : set.source;
}

void check_croppable(const MotionSet& set, const std::string& label, int min_frames) {
  for (std::int64_t i = 0; i < set.num_motions; ++i)
    if (set.lengths[i] < min_frames)
      throw InputError(set_label(set, label), "lengths",
                       fmt::format("length {} is below the {} frames the features need", set.lengths[i],
                                   min_frames),
                       i);
}

MultimodalityLayout multimodality_layout(const MotionSet& mm, const std::string& label, int times) {
  const std::string file = set_label(mm, label);
  if (mm.group.empty())
    throw InputError(file, "group", "a multimodality set needs 'group' (which prompt each motion is for)");
  std::map<std::int64_t, std::vector<std::int64_t>> by_group;
  for (std::int64_t i = 0; i < mm.num_motions; ++i) by_group[mm.group[i]].push_back(i);
  MultimodalityLayout layout;
  layout.prompts = static_cast<std::int64_t>(by_group.size());
  layout.repeats = static_cast<std::int64_t>(by_group.begin()->second.size());
  for (const auto& [g, members] : by_group) {
    if (static_cast<std::int64_t>(members.size()) != layout.repeats)
      throw InputError(file, "group",
                       fmt::format("group {} has {} motions but group {} has {}: every prompt needs the same "
                                   "number of repeats",
                                   g, members.size(), by_group.begin()->first, layout.repeats));
    layout.order.insert(layout.order.end(), members.begin(), members.end());
  }
  if (layout.repeats <= times)
    throw InputError(file, "group",
                     fmt::format("multimodality draws {} pairs out of the repeats of each prompt, so each "
                                 "prompt needs more than {} repeats (has {})",
                                 times, times, layout.repeats));
  return layout;
}

int diversity_times_for(std::int64_t n, int requested, const std::string& label,
                        std::vector<std::string>& warnings) {
  if (n > requested) return requested;
  if (n > 100) {
    warnings.push_back(fmt::format("{}: {} motions is not more than {}: diversity uses 100 pairs, as "
                                   "T2M-GPT and MoMask do",
                                   label, n, requested));
    return 100;
  }
  warnings.push_back(fmt::format("{}: {} motions are too few for diversity (needs more than 100)", label, n));
  return 0;
}

RowMatrixF embed_pass(const FeatureExtractor& fx, const MotionSet& set, const ProtocolSettings& s, int rep,
                      std::uint64_t pass) {
  const auto crops = s.random_crops ? draw_crops(set, s.crop_unit, fx.min_frames(), s.seed, rep, pass)
                                    : full_length_crops(set);
  return fx.embed_motions(set, crops);
}

void score_row(Row& row, const RowMatrixF& emb, const GaussianStats& reference, const FeatureExtractor& fx,
               const ProtocolSettings& s, int rep, std::uint64_t pass, std::vector<std::string>& warnings) {
  if (fx.embeds_text() && !row.motions->texts.empty()) {
    const auto captions = draw_captions(*row.motions, s.seed, rep, pass);
    const RowMatrixF text = fx.embed_texts(captions);
    const auto r = retrieval_scores(text, emb, s.batch_size, kTopK);
    row.values["matching_score"].push_back(r.matching_score);
    for (int k = 0; k < kTopK; ++k) row.values[fmt::format("r_precision_top{}", k + 1)].push_back(r.r_precision[k]);
  }
  const GaussianStats stats = gaussian_stats(emb);
  FrechetDiagnostics diagnostics;
  row.values["fid"].push_back(frechet_distance(reference.mu, reference.sigma, stats.mu, stats.sigma, &diagnostics));
  if (!diagnostics.warning.empty() && !row.warned_fid) {
    warnings.push_back(fmt::format("{}: FID: {}", row.label, diagnostics.warning));
    row.warned_fid = true;
  }
}

double row_multimodality(const Row& row, const RowMatrixF& emb, const ProtocolSettings& s, NumpyRandomState& rng) {
  const auto& L = row.mm_layout;
  const std::int64_t d = emb.cols();
  RowMatrixF grouped(L.prompts, L.repeats * d);
  for (std::int64_t p = 0; p < L.prompts; ++p)
    for (std::int64_t r = 0; r < L.repeats; ++r)
      grouped.block(p, r * d, 1, d) = emb.row(L.order[p * L.repeats + r]);
  return multimodality(grouped, static_cast<int>(L.repeats), s.multimodality_times, rng);
}

std::vector<Row> make_rows(const MotionSet& gt, const std::vector<ModelInput>& models, const FeatureExtractor& fx,
                           const ProtocolSettings& s, std::vector<std::string>& warnings) {
  std::vector<Row> rows;
  rows.push_back({"ground truth", true, &gt, nullptr, {}, 0, {}, false});
  for (const auto& m : models) rows.push_back({m.label, false, m.motions, m.mm_motions, {}, 0, {}, false});
  for (auto& row : rows) {
    check_croppable(*row.motions, row.label, std::max(fx.min_frames(), s.crop_unit));
    row.diversity_times = diversity_times_for(row.motions->num_motions, s.diversity_times, row.label, warnings);
    if (row.mm_motions) {
      check_croppable(*row.mm_motions, row.label, std::max(fx.min_frames(), s.crop_unit));
      row.mm_layout = multimodality_layout(*row.mm_motions, row.label, s.multimodality_times);
    }
    if (row.motions->fps != gt.fps)
      warnings.push_back(fmt::format("{}: {} fps differs from the ground truth's {} fps", row.label,
                                     row.motions->fps, gt.fps));
  }
  return rows;
}

ScoredRow summarise(const Row& row) {
  ScoredRow out{row.label, row.ground_truth, {}};
  for (const auto& info : metric_catalog()) {
    auto it = row.values.find(info.name);
    if (it == row.values.end()) continue;
    out.metrics.push_back({info.name, it->second, confidence_interval(it->second)});
  }
  return out;
}

}  // namespace

ScoreReport run_protocol(const MotionSet& gt, const std::vector<ModelInput>& models, FeatureExtractor& fx,
                         const ProtocolSettings& s, const ProgressFn& progress) {
  if (s.replications < 1) throw InputError("", "--replications", "must be at least 1");
  ScoreReport report;
  report.settings = s;
  report.features = fx.name();
  report.weights_file = fx.weights_file();
  check_croppable(gt, "ground truth", std::max(fx.min_frames(), s.crop_unit));
  std::vector<Row> rows = make_rows(gt, models, fx, s, report.warnings);
  fx.fit(gt);

  NumpyRandomState rng(s.seed);  // seeded once before the loop, never per replication
  const int steps_per_rep = 1 + static_cast<int>(rows.size());
  for (int rep = 0; rep < s.replications; ++rep) {
    if (progress) progress(rep * steps_per_rep, s.replications * steps_per_rep, "ground-truth reference pass");
    const GaussianStats reference = gaussian_stats(embed_pass(fx, gt, s, rep, 0));
    std::vector<RowMatrixF> embeddings;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (progress) progress(rep * steps_per_rep + 1 + int(k), s.replications * steps_per_rep, rows[k].label);
      const std::uint64_t pass = 1 + 2 * k;
      embeddings.push_back(embed_pass(fx, *rows[k].motions, s, rep, pass));
      score_row(rows[k], embeddings.back(), reference, fx, s, rep, pass, report.warnings);
    }
    for (std::size_t k = 0; k < rows.size(); ++k)
      if (rows[k].diversity_times > 0)
        rows[k].values["diversity"].push_back(diversity(embeddings[k], rows[k].diversity_times, rng));
    for (std::size_t k = 0; k < rows.size(); ++k)
      if (rows[k].mm_motions)
        rows[k].values["multimodality"].push_back(
            row_multimodality(rows[k], embed_pass(fx, *rows[k].mm_motions, s, rep, 2 + 2 * k), s, rng));
  }
  if (progress) progress(s.replications * steps_per_rep, s.replications * steps_per_rep, "done");
  for (const auto& row : rows) report.rows.push_back(summarise(row));
  return report;
}

}  // namespace unihm
