// OMOMO / CHOIS sequences -> motion set (layout and conventions in omomo_chois.hpp).
#include "baselines/omomo_chois.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "evaluator/features/humanml3d.hpp"
#include "io/input_error.hpp"

namespace unihm::baselines {
namespace {

std::string shape_text(const std::vector<std::int64_t>& s) {
  if (s.empty()) return "()";
  if (s.size() == 1) return fmt::format("({},)", s[0]);
  return fmt::format("({})", fmt::join(s, ", "));
}

// C = [[1,0,0],[0,0,1],[0,-1,0]]
constexpr double kC[9] = {1, 0, 0, 0, 0, 1, 0, -1, 0};

void matmul3(const double* a, const double* b, double* out) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

void rodrigues(const float* aa, double* R) {
  const double x = aa[0], y = aa[1], z = aa[2], th = std::sqrt(x * x + y * y + z * z);
  if (th < 1e-12) {
    for (int i = 0; i < 9; ++i) R[i] = (i % 4 == 0) ? 1.0 : 0.0;
    return;
  }
  const double kx = x / th, ky = y / th, kz = z / th, c = std::cos(th), s = std::sin(th), v = 1 - c;
  const double m[9] = {c + kx * kx * v,      kx * ky * v - kz * s, kx * kz * v + ky * s,
                       ky * kx * v + kz * s, c + ky * ky * v,      ky * kz * v - kx * s,
                       kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v};
  std::copy(m, m + 9, R);
}

// Rotation matrix -> axis-angle, stable near 0 and pi.
void matrix_to_axis_angle(const double* R, float* aa) {
  const double cos_t = std::clamp((R[0] + R[4] + R[8] - 1.0) / 2.0, -1.0, 1.0);
  const double th = std::acos(cos_t);
  double ax[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
  if (th < 1e-6) {
    for (int k = 0; k < 3; ++k) aa[k] = static_cast<float>(ax[k] / 2.0);
    return;
  }
  if (M_PI - th < 1e-3) {
    // axis from the symmetric part: R + I = 2 k k^T (1 - cos) ~ 2 k k^T
    const double d[3] = {R[0], R[4], R[8]};
    int i = d[0] >= d[1] && d[0] >= d[2] ? 0 : (d[1] >= d[2] ? 1 : 2);
    double k[3];
    k[i] = std::sqrt(std::max(0.0, (d[i] - cos_t) / (1 - cos_t)));
    for (int j = 0; j < 3; ++j)
      if (j != i) k[j] = (R[3 * i + j] + R[3 * j + i]) / (2 * (1 - cos_t) * k[i]);
    // sign from the antisymmetric part
    if (k[0] * ax[0] + k[1] * ax[1] + k[2] * ax[2] < 0)
      for (double& v : k) v = -v;
    const double norm = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    for (int j = 0; j < 3; ++j) aa[j] = static_cast<float>(k[j] / norm * th);
    return;
  }
  const double s = 2.0 * std::sin(th);
  for (int k = 0; k < 3; ++k) aa[k] = static_cast<float>(ax[k] / s * th);
}

const NpyArray* find(const HoiSequence& s, const char* key) {
  auto it = s.arrays.find(key);
  return it == s.arrays.end() ? nullptr : &it->second;
}

// A float array of one of the accepted shapes (T filled in), as float32.
std::vector<float> read_float(const HoiSequence& s, const char* key, const std::vector<std::vector<std::int64_t>>& shapes,
                              std::int64_t& frames, const std::string& expected) {
  const NpyArray* a = find(s, key);
  if (a == nullptr) throw InputError(s.label, key, fmt::format("missing required key (expected {})", expected));
  if (!a->is_floating())
    throw InputError(s.label, key, fmt::format("wrong dtype: expected float, got {}", a->dtype_name()));
  bool ok = false;
  for (const auto& shape : shapes) {
    if (shape.size() != a->shape.size()) continue;
    bool match = true;
    for (std::size_t d = 0; d < shape.size(); ++d)
      match = match && (shape[d] == -1 ? (frames < 0 || a->shape[d] == frames) : a->shape[d] == shape[d]);
    ok = ok || match;
  }
  if (!ok) {
    std::string want = expected;
    if (frames >= 0) want += fmt::format(" with T = {}", frames);
    throw InputError(s.label, key, fmt::format("wrong shape: expected {}, got {}", want, shape_text(a->shape)));
  }
  if (frames < 0 && !a->shape.empty()) frames = a->shape[0];
  std::vector<float> v = a->to_float32();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw InputError(s.label, key, fmt::format("non-finite value at element {}", i));
  return v;
}


// Scale per frame (T,), from (T,), (1,) or a scalar; 1 when the key is absent.
std::vector<float> read_scale(const HoiSequence& s, const char* key, std::int64_t t) {
  const NpyArray* sc = find(s, key);
  if (sc == nullptr) return std::vector<float>(static_cast<std::size_t>(t), 1.0f);
  std::int64_t st = -1;
  if (sc->size() == 1 && sc->shape.size() <= 1)
    return std::vector<float>(static_cast<std::size_t>(t), read_float(s, key, {{}, {1}}, st, "a scalar, (1,) or (T,)")[0]);
  st = t;
  return read_float(s, key, {{-1}}, st, "a scalar, (1,) or (T,)");
}

// One rigid object part, converted to y-up.
struct Part {
  std::vector<float> trans, rot;  // (T, 3), (T, 3, 3)
  float scale = 1.0f;             // constant over the sequence (1 when folded into rot)
};

Part read_part(const HoiSequence& s, const std::string& prefix, std::int64_t t, const HoiOptions& options) {
  const std::string rot_key = prefix + "rot", trans_key = prefix + "trans", scale_key = prefix + "scale";
  std::vector<float> rot = read_float(s, rot_key.c_str(), {{-1, 3, 3}}, t, "(T, 3, 3)");
  std::vector<float> tr = read_float(s, trans_key.c_str(), {{-1, 3}, {-1, 3, 1}}, t, "(T, 3) or (T, 3, 1)");
  std::vector<float> scale = read_scale(s, scale_key.c_str(), t);
  Part p;
  if (!options.fold_scale) {
    for (std::int64_t f = 0; f < t; ++f)
      if (std::abs(scale[f] - scale[0]) > 1e-4f * std::max(1.0f, std::abs(scale[0])))
        throw InputError(s.label, scale_key,
                         fmt::format("scale {} at frame {} but {} at frame 0: the motion-set schema has one scale "
                                     "per motion; fold the scale into object_rot (CLI --fold-object-scale, Python "
                                     "fold_scale=True)",
                                     scale[f], f, scale[0]));
    p.scale = scale[0];
  }
  p.trans.resize(static_cast<std::size_t>(t) * 3);
  p.rot.resize(static_cast<std::size_t>(t) * 9);
  for (std::int64_t f = 0; f < t; ++f) {
    z_up_to_y_up(&tr[3 * f], &p.trans[3 * f]);
    double R[9], CR[9];
    for (int k = 0; k < 9; ++k) R[k] = rot[9 * f + k];
    matmul3(kC, R, CR);
    const double fold = options.fold_scale ? scale[f] : 1.0;
    for (int k = 0; k < 9; ++k) p.rot[9 * f + k] = static_cast<float>(CR[k] * fold);
  }
  return p;
}

struct Parsed {
  std::int64_t frames = 0;
  std::vector<float> joints, root_trans, root_orient, body_pose;  // y-up
  bool has_params = false, has_object = false, has_bottom = false;
  std::string obj_name;
  Part top, bottom;
};

// The subject's skeleton as absolute rest joints with the pelvis at 0 (rest_offsets[j] is joint j's
// offset from its parent; row 0 is replaced by the pelvis position, as OMOMO does).
std::array<float, 66> own_rest_joints(const HoiSequence& s) {
  std::int64_t any = -1;
  std::vector<float> off = read_float(s, "rest_offsets", {{24, 3}, {22, 3}}, any, "(24, 3) or (22, 3)");
  std::array<float, 66> rest{};
  for (int j = 1; j < kNumJoints; ++j)
    for (int k = 0; k < 3; ++k) rest[3 * j + k] = rest[3 * kSmplParents[j] + k] + off[3 * j + k];
  return rest;
}

void parse_body(const HoiSequence& s, Parsed& p) {
  std::int64_t t = -1;
  if (find(s, "global_jpos") && !find(s, "trans")) {  // CHOIS results: joints only
    std::vector<float> j = read_float(s, "global_jpos", {{-1, 24, 3}, {-1, 22, 3}}, t, "(T, 24, 3) or (T, 22, 3)");
    if (t < 1) throw InputError(s.label, "global_jpos", "no frames (T = 0)");
    const std::int64_t per_frame = static_cast<std::int64_t>(j.size()) / t;
    p.frames = t;
    p.joints.resize(static_cast<std::size_t>(t) * 66);
    for (std::int64_t f = 0; f < t; ++f)
      for (int k = 0; k < kNumJoints; ++k) z_up_to_y_up(&j[f * per_frame + 3 * k], &p.joints[f * 66 + 3 * k]);
    return;
  }
  std::vector<float> trans = read_float(s, "trans", {{-1, 3}}, t, "(T, 3)");
  if (t < 1) throw InputError(s.label, "trans", "no frames (T = 0)");
  std::vector<float> orient = read_float(s, "root_orient", {{-1, 3}}, t, "(T, 3)");
  p.body_pose = read_float(s, "pose_body", {{-1, 63}, {-1, 21, 3}}, t, "(T, 63) or (T, 21, 3)");
  p.frames = t;
  p.has_params = true;
  const bool own = find(s, "rest_offsets") != nullptr;
  if (own != (find(s, "trans2joint") != nullptr))
    throw InputError(s.label, own ? "trans2joint" : "rest_offsets",
                     "missing: rest_offsets and trans2joint come together (the subject's skeleton)");
  std::array<float, 66> rest = kSmplNeutralRestJoints;
  std::vector<float> pelvis_offset(static_cast<std::size_t>(t) * 3);  // pelvis = rest[0] + offset
  if (own) {
    rest = own_rest_joints(s);
    std::int64_t any = -1;
    std::vector<float> t2j = read_float(s, "trans2joint", {{3}, {1, 3}}, any, "(3,) or (1, 3)");
    for (std::int64_t f = 0; f < t; ++f)
      for (int k = 0; k < 3; ++k) pelvis_offset[3 * f + k] = trans[3 * f + k] - t2j[k];
  } else {
    pelvis_offset = trans;
  }
  std::vector<float> joints_zup(static_cast<std::size_t>(t) * 66);
  smpl_joints_from_axis_angle(orient.data(), p.body_pose.data(), pelvis_offset.data(), static_cast<int>(t), rest.data(),
                              joints_zup.data());
  p.joints.resize(joints_zup.size());
  for (std::size_t k = 0; k < joints_zup.size(); k += 3) z_up_to_y_up(&joints_zup[k], &p.joints[k]);
  p.root_trans.resize(static_cast<std::size_t>(t) * 3);
  p.root_orient.resize(static_cast<std::size_t>(t) * 3);
  const float* j0 = kSmplNeutralRestJoints.data();
  for (std::int64_t f = 0; f < t; ++f) {
    for (int k = 0; k < 3; ++k) p.root_trans[3 * f + k] = p.joints[f * 66 + k] - j0[k];
    double R[9], CR[9];
    rodrigues(&orient[3 * f], R);
    matmul3(kC, R, CR);
    matrix_to_axis_angle(CR, &p.root_orient[3 * f]);
  }
}

void parse_object(const HoiSequence& s, Parsed& p, const HoiOptions& options) {
  const bool named = find(s, "obj_name") || find(s, "seq_name");
  if (!find(s, "obj_rot") && !find(s, "obj_trans") && !find(s, "obj_name")) return;
  for (const char* key : {"obj_rot", "obj_trans"})
    if (!find(s, key)) throw InputError(s.label, key, "missing: obj_rot and obj_trans come together");
  if (!named) throw InputError(s.label, "obj_name", "missing: neither obj_name nor seq_name names the object");
  if (const NpyArray* name = find(s, "obj_name")) {
    if (name->dtype != DType::unicode || name->size() != 1 || name->shape.size() > 1)
      throw InputError(s.label, "obj_name",
                       fmt::format("expected one string, got {} {}", name->dtype_name(), shape_text(name->shape)));
    p.obj_name = name->to_strings()[0];
  } else {  // OMOMO's loader: object_name = seq_name.split("_")[1]
    const std::string seq = hoi_sequence_name(s);
    const auto a = seq.find('_'), b = a == std::string::npos ? a : seq.find('_', a + 1);
    if (a == std::string::npos)
      throw InputError(s.label, "seq_name",
                       fmt::format("'{}' has no '_<object>' part to name the object (OMOMO's <subject>_<object>_<n>)", seq));
    p.obj_name = seq.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
  }
  p.top = read_part(s, "obj_", p.frames, options);
  p.has_object = true;
  if (find(s, "obj_bottom_rot") || find(s, "obj_bottom_trans")) {
    p.bottom = read_part(s, "obj_bottom_", p.frames, options);
    p.has_bottom = true;
  }
}

template <typename F>
void require_same(const std::vector<HoiSequence>& seqs, const std::vector<Parsed>& parsed, F flag, const char* key,
                  const char* what) {
  for (std::size_t i = 1; i < parsed.size(); ++i)
    if (flag(parsed[i]) != flag(parsed[0]))
      throw InputError(seqs[i].label, key,
                       fmt::format("{} {}, unlike {}: all sequences of a set need the same kind",
                                   flag(parsed[i]) ? "has" : "lacks", what, seqs[0].label));
}

// Copies one (frames, width) block per motion into (N, T, width); rows past a length get `fill`.
NpyArray pack(const std::vector<Parsed>& parsed, std::int64_t T, int width,
              const std::vector<float>& (*field)(const Parsed&), const float* fill = nullptr) {
  const std::int64_t n = static_cast<std::int64_t>(parsed.size());
  std::vector<float> out(static_cast<std::size_t>(n * T * width), 0.0f);
  for (std::int64_t i = 0; i < n; ++i) {
    const std::vector<float>& v = field(parsed[i]);
    float* dst = out.data() + i * T * width;
    std::copy(v.begin(), v.end(), dst);
    const std::int64_t from = v.empty() ? 0 : parsed[i].frames;
    if (fill)
      for (std::int64_t f = from; f < T; ++f) std::copy(fill, fill + width, dst + f * width);
  }
  std::vector<std::int64_t> shape = {n, T, width};
  if (width == 9) shape = {n, T, 3, 3};
  return NpyArray::from_float32(shape, out.data());
}

constexpr float kIdentity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

void write_objects(const std::vector<Parsed>& parsed, std::int64_t T, MotionSet& set) {
  const std::int64_t n = set.num_motions;
  std::vector<std::string> names, bottom_names;
  std::vector<float> scale, bottom_scale;
  bool any_bottom = false;
  for (const auto& p : parsed) {
    names.push_back(p.obj_name);
    scale.push_back(p.top.scale);
    bottom_names.push_back(p.has_bottom ? p.obj_name + "_bottom" : "");
    bottom_scale.push_back(p.has_bottom ? p.bottom.scale : 1.0f);
    any_bottom = any_bottom || p.has_bottom;
  }
  set.extras["object_name"] = NpyArray::from_strings({n}, names);
  set.extras["object_trans"] = pack(parsed, T, 3, [](const Parsed& p) -> const std::vector<float>& { return p.top.trans; });
  set.extras["object_rot"] = pack(parsed, T, 9, [](const Parsed& p) -> const std::vector<float>& { return p.top.rot; }, kIdentity);
  set.extras["object_scale"] = NpyArray::from_float32({n}, scale.data());
  if (!any_bottom) return;
  set.extras["object_bottom_name"] = NpyArray::from_strings({n}, bottom_names);
  set.extras["object_bottom_trans"] =
      pack(parsed, T, 3, [](const Parsed& p) -> const std::vector<float>& { return p.bottom.trans; });
  set.extras["object_bottom_rot"] =
      pack(parsed, T, 9, [](const Parsed& p) -> const std::vector<float>& { return p.bottom.rot; }, kIdentity);
  set.extras["object_bottom_scale"] = NpyArray::from_float32({n}, bottom_scale.data());
}

}  // namespace

void z_up_to_y_up(const float* in, float* out) {
  const float x = in[0], y = in[1], z = in[2];
  out[0] = x;
  out[1] = z;
  out[2] = -y;
}

HoiSequence load_hoi_npz(const std::string& path) { return {path, load_npz(path), {}}; }

std::string hoi_sequence_name(const HoiSequence& s) {
  if (const NpyArray* name = find(s, "seq_name")) {
    if (name->dtype != DType::unicode || name->size() != 1)
      throw InputError(s.label, "seq_name", fmt::format("expected one string, got {} {}", name->dtype_name(),
                                                        shape_text(name->shape)));
    return name->to_strings()[0];
  }
  std::string stem = s.label.substr(s.label.find_last_of('/') + 1);
  return stem.substr(0, stem.rfind('.'));
}

MotionSet convert_omomo_chois(const std::vector<HoiSequence>& sequences, const HoiOptions& options) {
  if (sequences.empty()) throw InputError("", "", "no OMOMO/CHOIS sequence given");
  std::vector<Parsed> parsed;
  for (const auto& s : sequences) {
    Parsed p;
    parse_body(s, p);
    parse_object(s, p, options);
    parsed.push_back(std::move(p));
  }
  require_same(sequences, parsed, [](const Parsed& p) { return p.has_params; }, "trans", "body parameters");
  require_same(sequences, parsed, [](const Parsed& p) { return p.has_object; }, "obj_rot", "an object");
  bool any_text = false;
  for (const auto& s : sequences) any_text = any_text || !s.texts.empty();

  MotionSet set;
  set.fps = 30.0;
  set.num_motions = static_cast<std::int64_t>(parsed.size());
  for (const auto& p : parsed) set.max_frames = std::max(set.max_frames, p.frames);
  const std::int64_t n = set.num_motions, T = set.max_frames;
  set.joints.assign(static_cast<std::size_t>(n * T) * 66, 0.0f);
  std::size_t k = 0;
  for (const auto& s : sequences) k = std::max(k, s.texts.size());
  for (std::int64_t i = 0; i < n; ++i) {
    std::copy(parsed[i].joints.begin(), parsed[i].joints.end(), set.frame(i, 0));
    set.lengths.push_back(parsed[i].frames);
    if (any_text) {
      if (sequences[i].texts.empty()) throw InputError(sequences[i].label, "", "no caption for this sequence");
      std::vector<std::string> texts = sequences[i].texts;
      texts.resize(k);
      set.texts.push_back(std::move(texts));
    }
  }
  if (parsed[0].has_params) {
    set.extras["root_trans"] = pack(parsed, T, 3, [](const Parsed& p) -> const std::vector<float>& { return p.root_trans; });
    set.extras["root_orient"] = pack(parsed, T, 3, [](const Parsed& p) -> const std::vector<float>& { return p.root_orient; });
    set.extras["body_pose"] = pack(parsed, T, 63, [](const Parsed& p) -> const std::vector<float>& { return p.body_pose; });
  }
  if (parsed[0].has_object) write_objects(parsed, T, set);
  validate_motion_set(set, sequences[0].label);
  return set;
}

}  // namespace unihm::baselines
