// `unihm-eval sample`: the built-in UniHM sampler -> a motion set .npz (model/sampler.hpp,
// evaluator/unihm_sampling.hpp for the file formats).
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/progress.hpp"
#include "io/input_error.hpp"
#include "io/text_file.hpp"
#include "io/motion_set.hpp"
#include "evaluator/unihm_sampling.hpp"

namespace unihm::cli {

namespace {
namespace fs = std::filesystem;

struct SampleCliOptions {
  std::string weights, texts, scene, object, waypoints, out, bpe;
  std::uint64_t seed = 0;
  int frames = 196, top_k = 0, threads = 0;
  std::optional<float> guidance, temperature;
  bool greedy = false, top_k_given = false;
};

std::vector<SampleRequest> build_requests(const SampleCliOptions& o, const Sampler& sampler,
                                          const std::vector<PromptSpec>& prompts, const SceneVoxels* scene,
                                          SampledSetInfo& info) {
  const UniHMModel& m = sampler.model();
  std::vector<RowMatrixF> waypoints;
  if (!o.waypoints.empty()) waypoints = read_waypoints(o.waypoints, prompts, sampler);
  std::optional<Eigen::RowVectorXf> object_latent, scene_latent;
  if (!o.object.empty()) {
    if (!m.object) throw InputError(o.weights, "--object", "the checkpoint has no object encoder (object.*)");
    const RowMatrixF pts = load_object_points(o.object, m.object->config().num_points, o.seed);
    object_latent = m.object->encode(pts);  // once for every prompt
    if (m.dof() == 12) info.object_name = fs::path(o.object).stem().string();
  }
  if (scene) {
    if (!m.scene) throw InputError(o.weights, "--scene", "the checkpoint has no scene encoder (scene.*)");
    scene_latent = m.scene->encode(scene->view());
    info.scene_name = fs::path(o.scene).stem().string();
  }
  std::vector<SampleRequest> reqs(prompts.size());
  for (std::size_t i = 0; i < prompts.size(); ++i) {
    reqs[i].text = prompts[i].text;
    reqs[i].frames = prompts[i].frames;
    if (!waypoints.empty()) reqs[i].waypoints = waypoints[i];
    reqs[i].object_latent = object_latent;
    reqs[i].scene_latent = scene_latent;
  }
  return reqs;
}

int run_sample(const SampleCliOptions& o) {
  if (o.greedy && (o.top_k_given || o.temperature))
    throw InputError("", "--greedy", "conflicts with --top-k / --temperature (those select seeded sampling)");
  if (o.threads < 0) throw InputError("", "--threads", "must be >= 0 (0 = all cores)");
  if (o.threads > 0) omp_set_num_threads(o.threads);
  check_output_folder(o.out);
  const auto t0 = std::chrono::steady_clock::now();
  const Sampler sampler = Sampler::load(o.weights, o.bpe);
  const UniHMModel& m = sampler.model();
  const std::vector<PromptSpec> prompts = read_prompts(o.texts, o.frames, m.settings.max_frames);
  std::optional<SceneVoxels> scene;
  if (!o.scene.empty()) scene = load_scene_voxels(o.scene);
  SampledSetInfo info;
  const std::vector<SampleRequest> reqs = build_requests(o, sampler, prompts, scene ? &*scene : nullptr, info);

  SampleOptions opt;
  opt.seed = o.seed;
  opt.guidance = o.guidance;
  opt.greedy = !(o.top_k_given || o.temperature);
  opt.top_k = o.top_k;
  opt.temperature = o.temperature.value_or(1.0f);
  // Batches of a few prompts run in parallel; the bar moves per batch.
  ProgressBar bar(::isatty(fileno(stderr)) != 0);
  const std::size_t per_batch = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  std::vector<SampleResult> results;
  for (std::size_t start = 0; start < reqs.size(); start += per_batch) {
    const std::size_t end = std::min(reqs.size(), start + per_batch);
    opt.sample_index = start;
    std::vector<SampleRequest> batch(reqs.begin() + static_cast<std::ptrdiff_t>(start),
                                     reqs.begin() + static_cast<std::ptrdiff_t>(end));
    std::vector<SampleResult> r;
    try {
      r = sampler.sample_many(batch, opt);
    } catch (const std::invalid_argument& e) {
      throw InputError(o.texts, fmt::format("line {}", prompts[start].line), e.what());
    }
    for (auto& x : r) results.push_back(std::move(x));
    bar.update(static_cast<int>(results.size()), static_cast<int>(reqs.size()), "sampling");
  }
  std::vector<std::string> texts;
  for (const auto& p : prompts) texts.push_back(p.text);
  const MotionSet set = motion_set_from_samples(results, texts, m, info);
  save_motion_set(o.out, set);

  SampleTiming sum;
  for (const auto& r : results) {
    sum.text_ms += r.timing.text_ms, sum.backbone_ms += r.timing.backbone_ms;
    sum.denoiser_ms += r.timing.denoiser_ms, sum.decoder_ms += r.timing.decoder_ms, sum.total_ms += r.timing.total_ms;
  }
  const double n = static_cast<double>(results.size());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print(stderr, "sampled {} motion(s) in {:.2f} s; per sample {:.0f} ms (text {:.1f}, backbone {:.1f}, denoiser {:.1f}, decoder {:.1f})\n",
             results.size(), wall, sum.total_ms / n, sum.text_ms / n, sum.backbone_ms / n, sum.denoiser_ms / n,
             sum.decoder_ms / n);
  fmt::print("wrote {}: {} motions, up to {} frames at {} fps\n", o.out, set.num_motions, set.max_frames, set.fps);
  return 0;
}

}  // namespace

void add_sample_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<SampleCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sample",
      "Generate motions with the built-in UniHM sampler (CPU) and write them as a motion set .npz.\n"
      "Prompts file: one prompt per line ('#' comments and blank lines skipped); a line '<frames>|<text>' "
      "sets that prompt's length, others use --frames.");
  cmd->add_option("--weights", o->weights, "UniHM weight file (.safetensors)")->required();
  cmd->add_option("--texts", o->texts, "prompts file, one per line")->required();
  cmd->add_option("--out", o->out, "output motion set (.npz)")->required();
  cmd->add_option("--seed", o->seed, "random seed (noise and token draws), default 0");
  cmd->add_option("--frames", o->frames, "frames per motion when a line gives none (default 196)");
  cmd->add_option("--scene", o->scene, "scene occupancy grid .npy (bool/uint8 (nx, ny, nz), y-up)");
  cmd->add_option("--object", o->object, "object mesh (.obj/.ply) in its rest frame");
  cmd->add_option("--waypoints", o->waypoints,
                  "guiding waypoints .npy: (W, dof) for all prompts or (N, W, dof), one per second of motion");
  cmd->add_option("--guidance", o->guidance, "classifier-free guidance scale (default: the checkpoint's)");
  cmd->add_flag("--greedy", o->greedy, "argmax tokens (the default)");
  cmd->add_option("--top-k", o->top_k, "seeded top-k token sampling (0 = all codes)")
      ->each([o](const std::string&) { o->top_k_given = true; });
  cmd->add_option("--temperature", o->temperature, "temperature of seeded token sampling");
  cmd->add_option("--bpe", o->bpe, "CLIP BPE merges file (checkpoints with a CLIP text encoder)");
  cmd->add_option("--threads", o->threads, "OpenMP threads (default: all cores)");
  cmd->callback([o, &action] { action = [o] { return run_sample(*o); }; });
}

}  // namespace unihm::cli
