// `unihm-eval score`: motion sets in, the replication protocol, results JSON out.
#include <fmt/format.h>

#include <filesystem>
#include <optional>

#include "cli/command_line.hpp"
#include "cli/commands.hpp"
#include "evaluator/dataset_defaults.hpp"
#include "cli/progress.hpp"
#include "cli/report_output.hpp"
#include "io/input_error.hpp"
#include "io/motion_set.hpp"
#include "evaluator/physical/physical_scoring.hpp"
#include "evaluator/physical/physical_shards.hpp"
#include "evaluator/plausibility.hpp"
#include "evaluator/protocol_draws.hpp"
#include "evaluator/set_conversion.hpp"
#include "evaluator/set_sizes.hpp"
#include "cli/score_options.hpp"
#include "evaluator/shards.hpp"
#include "io/text_file.hpp"

namespace unihm::cli {

bool wants_physical(const ScoreOptions& o, const ScoreInputs& in) {
  if (o.no_physical) return false;
  bool any = carries_physical_inputs(in.gt);
  for (const auto& g : in.gens) any = any || carries_physical_inputs(g);
  return any;
}

namespace {
std::string beside_gt(const ScoreOptions& o, const std::string& folder) {
  return (std::filesystem::path(o.gt).parent_path() / folder).string();
}

int run_score(const ScoreOptions& o) {
  check_output_folder(o.out);
  auto in = load_score_inputs(o);
  ProgressBar bar(!o.quiet);
  const auto progress = [&](int d, int t, const std::string& w) { bar.update(d, t, w); };
  if (!o.shard.empty()) {  // embed this shard's items only; `merge` scores the shards
    if (o.out.empty()) throw InputError("", "--out", "--shard needs --out SHARD.npz");
    const ShardSpec spec = parse_shard(o.shard);
    std::optional<PhysicalRows> physical;  // first, so a missing mesh fails before the embedding
    if (wants_physical(o, *in))
      physical = compute_physical_rows(in->gt, in->models, physical_options(o), in->settings.max_generated, spec);
    NpzArchive shard = embed_shard(in->gt, in->models, *in->extractor, in->settings, spec, progress);
    if (physical) add_physical_shard(shard, *physical, physical_options(o));
    shard["provenance"] = NpyArray::from_strings({}, {provenance_json(in->labels).dump()});
    bar.update(0, 0, "");
    save_npz(o.out, shard);
    fmt::print("shard {} written to {}\n", o.shard, o.out);
    return 0;
  }
  // Physical metrics first: a missing mesh or grid fails before the long protocol runs.
  std::optional<PhysicalRows> physical;
  if (wants_physical(o, *in)) physical = compute_physical_rows(in->gt, in->models, physical_options(o), in->settings.max_generated);
  std::unique_ptr<ProtocolDraws> draws =
      o.replay.empty() ? make_stream_draws(in->settings.seed) : make_replay_draws(o.replay, in->settings.replications);
  RecordingDraws recorder(std::move(draws), in->settings.replications);
  ScoreReport report = run_protocol(in->gt, in->models, *in->extractor, in->settings, progress, &recorder);
  bar.update(0, 0, "");
  report.driver = o.driver;
  report.warnings.insert(report.warnings.begin(), in->warnings.begin(), in->warnings.end());
  if (physical) append_physical_series(report, *physical, in->settings.seed, in->settings.replications);
  if (!o.dump_draws.empty()) recorder.write(o.dump_draws);
  emit_report(report, in->labels, o.out, o.decimals);
  return 0;
}
}  // namespace

void add_protocol_options(CLI::App* cmd, ScoreOptions& o) {
  cmd->add_option("--gt", o.gt, "ground-truth motion set (.npz)")->required();
  cmd->add_option("--gen", o.gen, "generated motion set(s) (.npz), one table row each")->required();
  cmd->add_option("--label", o.labels, "row label per --gen file (default: the file name)");
  cmd->add_option("--mm", o.mm,
                  "multimodality sets: one per --gen file in the same order, or LABEL=FILE for the --gen row LABEL "
                  "(repeated generations with a 'group' key naming the prompt of each motion)");
  cmd->add_option("--features", o.features,
                  "embedding: 'kinetic' or 'geometric' (weight-free features, README documents each dimension), "
                  "'embedded' (the synthetic benchmark's trained evaluator), or an evaluator .safetensors file "
                  "(tools/convert_t2m_evaluator.py makes one from finest.tar)")
      ->capture_default_str();
  cmd->add_option("--evaluator", o.features, "an evaluator .safetensors file (the same as --features FILE)");
  cmd->add_option("--glove-vectors", o.glove_vectors, "our_vab_data.npy, for the evaluator's text side");
  cmd->add_option("--glove-words", o.glove_words, "the GloVe word list as text, one word per line (README)");
  cmd->add_option("--replications", o.protocol.replications, "protocol replications")->capture_default_str();
  cmd->add_option("--seed", o.protocol.seed, "seed of every random stream (crops, captions, pairs)")
      ->capture_default_str();
  cmd->add_option("--batch-size", o.protocol.batch_size, "R-precision batch size (part of the metric)")
      ->capture_default_str();
  cmd->add_option("--diversity-times", o.protocol.diversity_times, "diversity pairs")->capture_default_str();
  cmd->add_option("--mm-times", o.protocol.multimodality_times, "multimodality pairs per prompt")
      ->capture_default_str();
  cmd->add_option("--driver", o.driver,
                  "reference driver: t2m (separate ground-truth pass), mdm (t2m + first 1024 generated items), "
                  "t2m-gpt | momask | mld | paired (each generated item paired with its ground-truth item's crop "
                  "pass and caption)")
      ->capture_default_str();
  cmd->add_option("--max-generated", o.protocol.max_generated, "score only the first N generated items (0: all)")
      ->capture_default_str();
  cmd->add_option("--replay", o.replay,
                  "read crops, caption choices and diversity/multimodality pairs from this .npz instead of drawing "
                  "them (README: 'Replaying a reference run')");
  cmd->add_option("--dump-draws", o.dump_draws, "write every choice this run made to this .npz (replay format)");
  cmd->add_flag("--no-crops", o.no_crops, "embed whole motions instead of the protocol's random crops");
  cmd->add_option("--dataset", o.dataset,
                  "dataset label for the results file; 'kit' (KIT-ML: 21 joints, 12.5 fps, the 251-d KIT evaluator) "
                  "and 'humanml3d' also check every set's skeleton (a KIT-ML ground truth implies kit)");
  cmd->add_option("--commit", o.commit, "git commit of the scored model, recorded in the results");
  cmd->add_option("--out", o.out, "results JSON to write (written only when scoring succeeds)");
  cmd->add_option("--decimals", o.decimals, "decimals in the terminal table")->capture_default_str();
  cmd->add_flag("--quiet", o.quiet, "no progress bar");
  cmd->add_option("--units", o.units,
                  "the unit of every set's joints: mm | cm | m, converted to the skeleton's (metres for the 22-joint "
                  "SMPL body)");
  cmd->add_option("--up", o.up, "the up axis of every set: y, or z (converted to y-up)")->capture_default_str();
  cmd->add_flag("--resample", o.resample,
                "resample sets whose fps differs from the ground truth's to its fps (linear interpolation of joint "
                "positions at k / fps); without it such a set is refused");
  cmd->add_flag("--no-plausibility-check", o.no_plausibility_check,
                "score sets even when their scale, up axis or joint order look wrong");
}

namespace {
std::string gen_label(const ScoreOptions& o, std::size_t i) {
  return o.labels.empty() ? std::filesystem::path(o.gen[i]).stem().string() : o.labels[i];
}

// --mm as one file per --gen file, or LABEL=FILE pairs; "" where a row has none.
std::vector<std::string> pair_mm_files(const ScoreOptions& o) {
  std::vector<std::string> out(o.gen.size());
  if (o.mm.empty()) return out;
  std::size_t labelled = 0;
  for (const auto& m : o.mm) {
    const auto eq = m.find('=');
    for (std::size_t i = 0; eq != std::string::npos && i < o.gen.size(); ++i)
      if (m.substr(0, eq) == gen_label(o, i)) {
        if (!out[i].empty()) throw InputError("", "--mm", fmt::format("two multimodality sets for '{}'", gen_label(o, i)));
        out[i] = m.substr(eq + 1);
        ++labelled;
        break;
      }
  }
  if (labelled == o.mm.size()) return out;
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < o.gen.size(); ++i) labels.push_back(gen_label(o, i));
  if (labelled > 0 || o.mm.size() != o.gen.size())
    throw InputError("", "--mm",
                     fmt::format("{} --mm values for {} --gen files: give one multimodality set per --gen file, in "
                                 "the same order, or LABEL=FILE for each (labels: {})",
                                 o.mm.size(), o.gen.size(), fmt::join(labels, ", ")));
  return o.mm;
}

// Loads a set, applies --units/--up/--resample, then the plausibility checks.
MotionSet load_checked(const ScoreOptions& o, const std::string& path, const MotionSet* gt,
                       std::vector<std::string>& warnings) {
  MotionSet set = load_motion_set(path);
  const double gt_fps = gt ? gt->fps : 0.0;
  convert_motion_set(set, SetConversion{o.units, o.up, o.resample ? gt_fps : 0.0}, path);
  PlausibilityOptions p{!o.no_plausibility_check, o.resample, gt_fps, gt ? static_cast<int>(gt->num_joints) : 0};
  for (auto& w : check_plausibility(set, path, p)) warnings.push_back(std::move(w));
  return set;
}

}  // namespace

std::unique_ptr<ScoreInputs> load_score_inputs(const ScoreOptions& o) {
  if (!o.labels.empty() && o.labels.size() != o.gen.size())
    throw InputError("", "--label", fmt::format("{} labels for {} --gen files", o.labels.size(), o.gen.size()));
  const std::vector<std::string> mm_files = pair_mm_files(o);
  auto in = std::make_unique<ScoreInputs>();
  in->extractor = make_feature_extractor(o.features, o.glove_vectors, o.glove_words);
  in->gt = load_checked(o, o.gt, nullptr, in->warnings);
  in->gens.reserve(o.gen.size());
  in->mms.resize(o.gen.size());
  for (const auto& path : o.gen) in->gens.push_back(load_checked(o, path, &in->gt, in->warnings));
  for (std::size_t i = 0; i < mm_files.size(); ++i)
    if (!mm_files[i].empty()) in->mms[i] = load_checked(o, mm_files[i], &in->gt, in->warnings);
  in->labels = RunLabels{o.dataset, o.commit, o.gt, o.gen, mm_files};
  for (std::size_t i = 0; i < in->gens.size(); ++i)
    in->models.push_back({gen_label(o, i), &in->gens[i], mm_files[i].empty() ? nullptr : &in->mms[i]});
  in->settings = o.protocol;
  in->settings.random_crops = !o.no_crops;
  apply_driver_preset(o.driver, in->settings);
  in->labels.dataset = apply_dataset(o.dataset, in->gt, in->models, in->settings);
  for (auto& w : check_set_sizes(in->gt, in->models, *in->extractor, in->settings)) in->warnings.push_back(std::move(w));
  record_provenance(in->labels, o.features, *in->extractor, in->gt, in->models,
                    make_invocation("command line", process_argv()));
  in->labels.replay_file = o.replay;
  return in;
}

PhysicalOptions physical_options(const ScoreOptions& o) {
  PhysicalOptions p;
  p.objects_dir = o.objects_dir.empty() ? beside_gt(o, "objects") : o.objects_dir;
  p.scenes_dir = o.scenes_dir.empty() ? beside_gt(o, "scenes") : o.scenes_dir;
  p.body_model = o.body_model;
  if (!(o.contact_threshold > 0.0f)) throw InputError("", "--contact-threshold", "must be a positive distance in metres");
  p.contact_threshold = p.contact_ratio_threshold = o.contact_threshold;
  if (o.proxy_points < 1 || o.proxy_points > 4096)
    throw InputError("", "--proxy-points", "must be between 1 and 4096 points per capsule");
  p.proxy_points_per_capsule = o.proxy_points;
  p.chois_rotation_compat = o.chois_rotation;
  p.sdf_mode = parse_sdf_mode(o.sdf_grid, "--sdf-grid");
  p.scene_out_of_bounds = parse_out_of_bounds(o.scene_out_of_bounds, "--scene-out-of-bounds");
  return p;
}

void add_physical_options(CLI::App* cmd, ScoreOptions& o) {
  cmd->add_option("--objects", o.objects_dir,
                  "folder of object meshes <object_name>.ply|.obj (default: objects/ beside --gt)");
  cmd->add_option("--scenes", o.scenes_dir,
                  "folder of scene grids <scene_name>.npy (+ <scene_name>.json with min and voxel_size; default: "
                  "scenes/ beside --gt)");
  cmd->add_option("--body-model", o.body_model,
                  "SMPL/SMPL-X .npz: body points by skinning root_trans/root_orient/body_pose (default: the "
                  "'vertices' key, else a capsule proxy body over the 22 joints)");
  cmd->add_option("--contact-threshold", o.contact_threshold, "contact distance in metres (CHOIS and UniHM: 0.05)")
      ->capture_default_str();
  cmd->add_option("--proxy-points", o.proxy_points,
                  "points per capsule of the proxy body (no --body-model and no 'vertices'); `demo` scores its "
                  "tables with 8, so `score --proxy-points 8` reproduces them from `demo --export` sets")
      ->capture_default_str();
  cmd->add_flag("--chois-rotation", o.chois_rotation,
                "map body points into the object frame with R (p - t) as CHOIS's code does, to reproduce published "
                "numbers (default: the correct R^T (p - t))");
  cmd->add_option("--sdf-grid", o.sdf_grid,
                  "object signed distance: 'exact' mesh distance, or 'chois256' (CHOIS's 256^3 grid, trilinear)")
      ->capture_default_str();
  cmd->add_option("--scene-out-of-bounds", o.scene_out_of_bounds,
                  "body points outside a scene grid count as 'free' or 'occupied' (TRUMANS/LINGO model code)")
      ->capture_default_str();
  cmd->add_flag("--no-physical", o.no_physical, "skip the physical metrics even when the sets name objects or scenes");
}

void add_score_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<ScoreOptions>();
  CLI::App* cmd = app.add_subcommand("score", "Score generated motion sets against ground truth (20 replications)");
  cmd->footer(
      "Example:\n  unihm-eval score --gt gt.npz --gen mine.npz --features kinetic --out results.json\n\n"
      "Motion sets are .npz files (README: 'Motion set files'). Each replication draws new random crops\n"
      "for every set, embeds them, and scores FID against a fresh ground-truth pass; diversity and\n"
      "multimodality pairs follow numpy's legacy stream seeded once with --seed. Exit codes: 0 success,\n"
      "2 bad input (the message names the file, the key and the sample).\n\n"
      "Physical metrics: when a set has 'object_name' (with object_trans (N,T,3), object_rot (N,T,3,3)) or\n"
      "'scene_name', score also computes contact (contact_ratio, contact_chois), penetration, object\n"
      "collision (collision_object, collision_omomo), scene collision (collision_scene) and foot_sliding\n"
      "for the ground truth and every --gen set, the same way. Meshes come from --objects (default\n"
      "objects/ beside --gt), grids from --scenes (default scenes/). Their per-replication values are a\n"
      "deterministic bootstrap over motions seeded by --seed (README: 'Physical metrics').\n"
      "  unihm-eval score --gt hoi/test.npz --gen hoi/mine.npz --objects hoi/objects --out hoi.json");
  add_protocol_options(cmd, *o);
  add_physical_options(cmd, *o);
  cmd->add_option("--shard", o->shard,
                  "embed only shard i of n (\"i/n\") and write it to --out; `unihm-eval merge` scores the shards");
  cmd->callback([o, &action] { action = [o] { return run_score(*o); }; });
}

}  // namespace unihm::cli
