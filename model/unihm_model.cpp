// Loads every UniHM network from one weight file (see unihm_model.hpp).
#include "model/unihm_model.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace unihm {

namespace {

bool has_prefix(const SafetensorsFile& f, const std::string& prefix) {
  for (const auto& name : f.names())
    if (name.compare(0, prefix.size(), prefix) == 0) return true;
  return false;
}

// Listed in unihm.components, or (no such key) any tensor under "<name>.".
bool component_present(const SafetensorsFile& f, const std::string& name) {
  const auto it = f.metadata().find("unihm.components");
  if (it == f.metadata().end()) return has_prefix(f, name + ".");
  std::stringstream ss(it->second);
  for (std::string item; std::getline(ss, item, ',');)
    if (item == name) return true;
  return false;
}

std::vector<float> parse_floats(const std::string& file, const std::string& key, const std::string& text) {
  std::vector<float> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    char* end = nullptr;
    const float x = std::strtof(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(x))
      throw WeightFileError(file, "", "metadata '" + key + "': '" + item + "' is not a finite number");
    v.push_back(x);
  }
  return v;
}

// Read as double (the schedule is computed in double, as the twin does from the same string).
double meta_double(const WeightReader& r, const std::string& key, double fallback) {
  const std::string text = r.meta_string(key, "");
  if (text.empty()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v))
    throw WeightFileError(r.file().path(), "", "metadata '" + key + "' = '" + text + "' is not a number");
  return v;
}

SamplerSettings read_settings(const WeightReader& r) {
  SamplerSettings s;
  const std::string& file = r.file().path();
  s.fps = r.meta_int("sampler.fps", 30);
  s.max_frames = r.meta_int("sampler.max_frames", 300);
  s.guidance_scale = r.meta_float("sampler.guidance_scale", 2.5f);
  s.ddim.steps = r.meta_int("sampler.ddim_steps", 20);
  s.ddim.train_steps = r.meta_int("sampler.train_steps", 1000);
  s.ddim.offset = r.meta_int("sampler.steps_offset", 1);
  s.ddim.beta_start = meta_double(r, "sampler.beta_start", 0.00085);
  s.ddim.beta_end = meta_double(r, "sampler.beta_end", 0.012);
  if (s.fps < 1 || s.max_frames < 1) throw WeightFileError(file, "", "metadata sampler.fps / max_frames must be positive");
  const std::string rest = r.meta_string("sampler.rest_joints", "");
  if (!rest.empty()) {
    s.rest_joints = parse_floats(file, "sampler.rest_joints", rest);
    if (s.rest_joints.size() != 66)
      throw WeightFileError(file, "", "metadata 'sampler.rest_joints' has " + std::to_string(s.rest_joints.size()) +
                                          " values, expected 66 (22 joints x 3)");
  }
  if (!r.meta_string("sampler.floor_height", "").empty())
    s.floor_height = static_cast<float>(meta_double(r, "sampler.floor_height", 0.0));
  s.clearance_margin = static_cast<float>(meta_double(r, "sampler.clearance_margin", 0.0));
  if (!(s.clearance_margin >= 0) || !std::isfinite(s.clearance_margin))
    throw WeightFileError(file, "", "metadata 'sampler.clearance_margin' must be a finite number >= 0 (metres)");
  try {
    DdimSchedule check(s.ddim);
  } catch (const std::invalid_argument& e) {
    throw WeightFileError(file, "", std::string("metadata sampler.*: ") + e.what());
  }
  return s;
}

}  // namespace

std::shared_ptr<const UniHMModel> UniHMModel::load(const std::string& path, const std::string& bpe_path) {
  const SafetensorsFile f = SafetensorsFile::open(path);
  auto m = std::make_shared<UniHMModel>();
  m->path = path;
  m->metadata = f.metadata();
  const WeightReader root(f, "");
  const std::string format = root.meta_string("unihm.format", "1");
  if (format != "1") throw WeightFileError(path, "", "metadata 'unihm.format' = '" + format + "': only format 1 is known");
  m->settings = read_settings(root);
  m->vae = LfqVae::load(f, "vae.");
  m->text = load_text_encoder(f, bpe_path);
  m->text_kind = f.has("text.token_embedding.weight") && root.meta_string("text.encoder", "clip") == "clip" ? "clip" : "builtin";
  if (component_present(f, "scene")) m->scene.emplace(WeightReader(f, "scene."));
  if (component_present(f, "object")) m->object.emplace(WeightReader(f, "object."));
  m->denoiser = Denoiser::load(WeightReader(f, "denoiser."), root.meta_int("backbone.width", 512));
  if (m->denoiser.config().object_at_hands && m->settings.rest_joints.empty())
    throw WeightFileError(path, "", "metadata denoiser.object_frame = \"hands\" needs sampler.rest_joints (the wrists' skeleton)");
  m->denoiser.set_rest_joints(m->settings.rest_joints);
  BackboneConfig dims;
  dims.codes = static_cast<int>(m->vae->num_codes());
  dims.dof = m->dof();
  dims.frames = m->vae->frames_per_token();
  dims.text_dim = m->text->dim();
  dims.scene_dim = m->scene ? m->scene->latent_dim() : 0;
  dims.object_dim = m->object ? m->object->dim() : 0;
  m->backbone = Backbone::load(WeightReader(f, "backbone."), dims);
  if (m->denoiser.config().frames != dims.frames)
    throw WeightFileError(path, "", "metadata denoiser.frames = " + std::to_string(m->denoiser.config().frames) +
                                        " differs from the VAE's " + std::to_string(dims.frames) + " frames per token");
  if (m->dof() != 6 && m->dof() != 12)
    throw WeightFileError(path, "", "metadata denoiser.dof = " + std::to_string(m->dof()) + ", expected 6 or 12");
  if (m->vae->input_dim() != 63)
    throw WeightFileError(path, "", "metadata vae.input_dim = " + std::to_string(m->vae->input_dim()) + ", expected 63");
  return m;
}

}  // namespace unihm
