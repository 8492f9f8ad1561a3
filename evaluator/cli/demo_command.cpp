// `unihm-eval demo`: the embedded synthetic benchmark end to end, no downloads.
#include <fmt/format.h>

#include <filesystem>

#include "evaluator/cli/commands.hpp"
#include "evaluator/cli/progress.hpp"
#include "evaluator/cli/report_output.hpp"
#include "evaluator/synthetic/benchmark.hpp"

namespace unihm::cli {

namespace {
struct DemoOptions {
  std::string out, features = "embedded", export_dir;
  SyntheticOptions synthetic;
  ProtocolSettings protocol;
  std::vector<float> noise_cm{0.1f, 0.2f, 0.5f, 1.0f};
  int mm_prompts = 32, mm_repeats = 30, decimals = 3;  // T2M uses 100 prompts; 32 keeps the demo quick
  bool quiet = false;
};

// A baseline: one generation per test item, and repeated generations for multimodality.
struct Baseline {
  std::string label, slug;
  MotionSet motions, mm;
};

// The first `prompts` test items, each `repeats` times (repeat-major, as MDM stores them).
MotionSet repeated_prompts(const MotionSet& test, int prompts, int repeats) {
  std::vector<std::int64_t> idx, group;
  for (int r = 0; r < repeats; ++r)
    for (int p = 0; p < prompts; ++p) {
      idx.push_back(p);
      group.push_back(p);
    }
  MotionSet set = test.subset(idx);
  set.group = group;
  return set;
}

std::vector<Baseline> make_baselines(const SyntheticBenchmark& b, const DemoOptions& o) {
  const std::uint64_t seed = o.synthetic.seed;
  const int prompts = static_cast<int>(std::min<std::int64_t>(o.mm_prompts, b.test.num_motions));
  const MotionSet prompts_set = repeated_prompts(b.test, prompts, o.mm_repeats);
  std::vector<Baseline> out;
  for (std::size_t k = 0; k < o.noise_cm.size(); ++k) {
    const float sigma = o.noise_cm[k] / 100.0f;
    MotionSet mm = with_joint_noise(prompts_set, sigma, seed + 1000 + k);
    mm.group = prompts_set.group;
    out.push_back({fmt::format("GT + noise {} cm", o.noise_cm[k]), fmt::format("noise_{}cm", o.noise_cm[k]),
                   with_joint_noise(b.test, sigma, seed + 100 + k), std::move(mm)});
  }
  out.push_back({"caption retrieval (train)", "caption_retrieval", caption_retrieval_baseline(b.train, b.test), {}});
  MotionSet random_mm = random_motion_baseline(b.train, prompts_set, seed + 2000);
  random_mm.group = prompts_set.group;
  out.push_back({"random motion (train)", "random_motion", random_motion_baseline(b.train, b.test, seed + 200),
                 std::move(random_mm)});
  return out;
}

void export_sets(const std::string& dir, const SyntheticBenchmark& b, const std::vector<Baseline>& baselines) {
  std::filesystem::create_directories(dir);
  save_motion_set(dir + "/train.npz", b.train);
  save_motion_set(dir + "/test.npz", b.test);
  for (const auto& bl : baselines) {
    save_motion_set(dir + "/" + bl.slug + ".npz", bl.motions);
    if (bl.mm.num_motions > 0) save_motion_set(dir + "/" + bl.slug + "_mm.npz", bl.mm);
  }
  fmt::print(stderr, "unihm-eval: benchmark sets written to {}\n", dir);
}

int run_demo(const DemoOptions& o) {
  auto extractor = make_feature_extractor(o.features);
  const SyntheticBenchmark bench = make_synthetic_benchmark(o.synthetic);
  const std::vector<Baseline> baselines = make_baselines(bench, o);
  if (!o.export_dir.empty()) export_sets(o.export_dir, bench, baselines);
  std::vector<ModelInput> models;
  for (const auto& bl : baselines)
    models.push_back({bl.label, &bl.motions, bl.mm.num_motions > 0 ? &bl.mm : nullptr});
  ProgressBar bar(!o.quiet);
  const ScoreReport report = run_protocol(bench.test, models, *extractor, o.protocol,
                                          [&](int d, int t, const std::string& w) { bar.update(d, t, w); });
  bar.update(0, 0, "");
  RunLabels labels{"synthetic (embedded)", "", "synthetic test split", {}, {}};
  for (const auto& bl : baselines) {
    labels.model_files.push_back("synthetic:" + bl.slug);
    labels.mm_files.push_back(bl.mm.num_motions > 0 ? "synthetic:" + bl.slug + "_mm" : "");
  }
  fmt::print("Embedded synthetic benchmark: {} train / {} test motions, {} action families\n",
             bench.train.num_motions, bench.test.num_motions, synthetic_action_families().size());
  emit_report(report, labels, o.out, o.decimals);
  return 0;
}
}  // namespace

void add_demo_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "Run the embedded synthetic benchmark end to end (no downloads)");
  cmd->footer(
      "Generates text-annotated motions, scores ground truth, ground truth with increasing joint noise,\n"
      "a caption-retrieval baseline and a random-motion baseline, and prints a Table-I-style table.\n"
      "Example:\n  unihm-eval demo --out results/demo.json\n"
      "  unihm-eval demo --export sets/   # also write the sets, to try `unihm-eval score` on them");
  cmd->add_option("--out", o->out, "results JSON to write");
  cmd->add_option("--features", o->features,
                  "'embedded' (the trained synthetic evaluator: fills R-precision and MM Dist), 'kinetic' or "
                  "'geometric'")
      ->capture_default_str();
  cmd->add_option("--replications", o->protocol.replications, "protocol replications")->capture_default_str();
  cmd->add_option("--seed", o->protocol.seed, "protocol seed")->capture_default_str();
  cmd->add_option("--benchmark-seed", o->synthetic.seed, "seed of the synthetic generator")->capture_default_str();
  cmd->add_option("--train", o->synthetic.train_motions, "training motions")->capture_default_str();
  cmd->add_option("--test", o->synthetic.test_motions, "test motions")->capture_default_str();
  cmd->add_option("--noise-cm", o->noise_cm, "joint noise levels of the noisy ground-truth rows (cm)")
      ->capture_default_str();
  cmd->add_option("--mm-prompts", o->mm_prompts, "prompts with repeated generations for multimodality")
      ->capture_default_str();
  cmd->add_option("--mm-repeats", o->mm_repeats, "generations per multimodality prompt")->capture_default_str();
  cmd->add_option("--export", o->export_dir, "also write the generated sets as .npz files into this folder");
  cmd->add_option("--decimals", o->decimals, "decimals in the terminal table")->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "no progress bar");
  cmd->callback([o, &action] { action = [o] { return run_demo(*o); }; });
}

}  // namespace unihm::cli
