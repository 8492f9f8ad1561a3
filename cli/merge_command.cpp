// `unihm-eval merge`: score the shards of a run made with `score --shard i/n` on many machines.
#include <fmt/format.h>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "cli/report_output.hpp"
#include "cli/score_options.hpp"
#include "evaluator/physical/physical_shards.hpp"
#include "evaluator/shards.hpp"
#include "io/text_file.hpp"

#include <optional>

namespace unihm::cli {

namespace {
struct MergeOptions {
  ScoreOptions score;
  std::vector<std::string> shards;
};

int run_merge(const MergeOptions& o) {
  check_output_folder(o.score.out);
  auto in = load_score_inputs(o.score);
  std::vector<ShardFile> shards = read_shards(o.shards, shard_fingerprint(in->gt, in->models, *in->extractor, in->settings));
  std::optional<PhysicalRows> physical;
  if (wants_physical(o.score, *in)) physical = physical_rows_from_shards(shards, physical_options(o.score));
  const auto embeddings = shard_embeddings(std::move(shards));
  ProgressBar bar(!o.score.quiet);
  ScoreReport report = run_protocol(in->gt, in->models, *in->extractor, in->settings,
                                    [&](int d, int t, const std::string& w) { bar.update(d, t, w); }, nullptr,
                                    embeddings.get());
  bar.update(0, 0, "");
  report.driver = o.score.driver;
  report.warnings.insert(report.warnings.begin(), in->warnings.begin(), in->warnings.end());
  if (physical) append_physical_series(report, *physical, in->settings.seed, in->settings.replications);
  emit_report(report, in->labels, o.score.out, o.score.decimals);
  return 0;
}
}  // namespace

void add_merge_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<MergeOptions>();
  CLI::App* cmd = app.add_subcommand("merge", "Score the shards of a run made with `score --shard i/n`");
  cmd->footer(
      "Give the shard files and exactly the options and inputs the shards were made with; the result is\n"
      "that of one `score` run, bit for bit. Example (two machines, then one merge):\n"
      "  unihm-eval score --gt gt.npz --gen mine.npz --shard 0/2 --out s0.npz   # machine A\n"
      "  unihm-eval score --gt gt.npz --gen mine.npz --shard 1/2 --out s1.npz   # machine B\n"
      "  unihm-eval merge s0.npz s1.npz --gt gt.npz --gen mine.npz --out results.json\n"
      "Physical metrics (sets with objects or scenes) travel in the shards: give merge the same physical\n"
      "options (--contact-threshold, --sdf-grid, ...); the mesh and grid folders are not needed again.");
  cmd->add_option("shards", o->shards, "shard files (.npz), any order")->required();
  add_protocol_options(cmd, o->score);
  add_physical_options(cmd, o->score);
  cmd->callback([o, &action] { action = [o] { return run_merge(*o); }; });
}

}  // namespace unihm::cli
