// OMOMO / CHOIS sequences -> motion set (layout and conventions in omomo_chois.hpp).
#include "baselines/omomo_chois.hpp"

#include <fmt/format.h>

#include <algorithm>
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

}  // namespace

void z_up_to_y_up(const float* in, float* out) {
  const float x = in[0], y = in[1], z = in[2];
  out[0] = x;
  out[1] = z;
  out[2] = -y;
}

HoiSequence load_hoi_npz(const std::string& path) { return {path, load_npz(path)}; }

MotionSet convert_omomo_chois(const std::vector<HoiSequence>& sequences, const HoiOptions& options) {
  if (sequences.empty()) throw InputError("", "", "no OMOMO/CHOIS sequence given");
  struct Parsed {
    std::int64_t frames = 0;
    std::vector<float> joints, root_trans, root_orient, body_pose, obj_trans, obj_rot;
    std::string obj_name;
    bool has_object = false;
  };
  std::vector<Parsed> parsed;
  const float* rest = kSmplNeutralRestJoints.data();
  for (const auto& s : sequences) {
    Parsed p;
    std::int64_t t = -1;
    std::vector<float> trans = read_float(s, "trans", {{-1, 3}}, t, "(T, 3)");
    if (t < 1) throw InputError(s.label, "trans", "no frames (T = 0)");
    std::vector<float> orient = read_float(s, "root_orient", {{-1, 3}}, t, "(T, 3)");
    p.body_pose = read_float(s, "pose_body", {{-1, 63}, {-1, 21, 3}}, t, "(T, 63) or (T, 21, 3)");
    p.frames = t;
    const int frames = static_cast<int>(t);
    std::vector<float> joints_zup(static_cast<std::size_t>(t) * 66);
    smpl_joints_from_axis_angle(orient.data(), p.body_pose.data(), trans.data(), frames, nullptr, joints_zup.data());
    p.joints.resize(joints_zup.size());
    for (std::size_t k = 0; k < joints_zup.size(); k += 3) z_up_to_y_up(&joints_zup[k], &p.joints[k]);
    p.root_trans.resize(static_cast<std::size_t>(t) * 3);
    p.root_orient.resize(static_cast<std::size_t>(t) * 3);
    for (std::int64_t f = 0; f < t; ++f) {
      float pelvis[3] = {rest[0] + trans[3 * f], rest[1] + trans[3 * f + 1], rest[2] + trans[3 * f + 2]}, py[3];
      z_up_to_y_up(pelvis, py);
      for (int k = 0; k < 3; ++k) p.root_trans[3 * f + k] = py[k] - rest[k];
      double R[9], CR[9];
      rodrigues(&orient[3 * f], R);
      matmul3(kC, R, CR);
      matrix_to_axis_angle(CR, &p.root_orient[3 * f]);
    }
    const bool any_object = find(s, "obj_name") || find(s, "obj_rot") || find(s, "obj_trans");
    if (any_object) {
      for (const char* key : {"obj_name", "obj_rot", "obj_trans"})
        if (!find(s, key))
          throw InputError(s.label, key, "missing: obj_name, obj_rot and obj_trans come together (or none of them)");
      const NpyArray* name = find(s, "obj_name");
      if (name->dtype != DType::unicode || name->size() != 1 || name->shape.size() > 1)
        throw InputError(s.label, "obj_name",
                         fmt::format("expected one string, got {} {}", name->dtype_name(), shape_text(name->shape)));
      p.obj_name = name->to_strings()[0];
      std::vector<float> rot = read_float(s, "obj_rot", {{-1, 3, 3}}, t, "(T, 3, 3)");
      std::vector<float> tr = read_float(s, "obj_trans", {{-1, 3}, {-1, 3, 1}}, t, "(T, 3) or (T, 3, 1)");
      std::vector<float> scale(static_cast<std::size_t>(t), 1.0f);
      if (const NpyArray* sc = find(s, "obj_scale")) {
        std::int64_t st = -1;
        std::vector<float> v;
        if (sc->size() == 1 && sc->shape.size() <= 1) {
          v = read_float(s, "obj_scale", {{}, {1}}, st, "a scalar, (1,) or (T,)");
          scale.assign(scale.size(), v[0]);
        } else {
          st = t;
          scale = read_float(s, "obj_scale", {{-1}}, st, "a scalar, (1,) or (T,)");
        }
      }
      for (std::int64_t f = 0; f < t; ++f)
        if (!options.fold_scale && std::abs(scale[f] - 1.0f) > 1e-4f)
          throw InputError(s.label, "obj_scale",
                           fmt::format("scale {} at frame {}: the motion-set schema has no scale key; rescale the "
                                       "object mesh, or fold the scale into object_rot (CLI --fold-object-scale, "
                                       "Python fold_scale=True)",
                                       scale[f], f));
      p.obj_trans.resize(static_cast<std::size_t>(t) * 3);
      p.obj_rot.resize(static_cast<std::size_t>(t) * 9);
      for (std::int64_t f = 0; f < t; ++f) {
        z_up_to_y_up(&tr[3 * f], &p.obj_trans[3 * f]);
        double R[9], CR[9];
        for (int k = 0; k < 9; ++k) R[k] = rot[9 * f + k];
        matmul3(kC, R, CR);
        for (int k = 0; k < 9; ++k) p.obj_rot[9 * f + k] = static_cast<float>(CR[k] * (options.fold_scale ? scale[f] : 1.0f));
      }
      p.has_object = true;
    }
    parsed.push_back(std::move(p));
  }
  for (std::size_t i = 1; i < parsed.size(); ++i)
    if (parsed[i].has_object != parsed[0].has_object)
      throw InputError(sequences[i].label, "obj_name",
                       fmt::format("{} an object but {} {}: all sequences need one, or none", 
                                   parsed[i].has_object ? "has" : "has no", sequences[0].label,
                                   parsed[0].has_object ? "has one" : "does not"));

  MotionSet set;
  set.fps = 30.0;
  set.num_motions = static_cast<std::int64_t>(parsed.size());
  for (const auto& p : parsed) set.max_frames = std::max(set.max_frames, p.frames);
  const std::int64_t n = set.num_motions, T = set.max_frames;
  set.joints.assign(static_cast<std::size_t>(n * T) * 66, 0.0f);
  std::vector<float> rt(n * T * 3, 0.0f), ro(n * T * 3, 0.0f), bp(n * T * 63, 0.0f), ot(n * T * 3, 0.0f),
      orr(n * T * 9, 0.0f);
  std::vector<std::string> names;
  for (std::int64_t i = 0; i < n; ++i) {
    const Parsed& p = parsed[i];
    std::copy(p.joints.begin(), p.joints.end(), set.frame(i, 0));
    set.lengths.push_back(p.frames);
    std::copy(p.root_trans.begin(), p.root_trans.end(), rt.begin() + i * T * 3);
    std::copy(p.root_orient.begin(), p.root_orient.end(), ro.begin() + i * T * 3);
    std::copy(p.body_pose.begin(), p.body_pose.end(), bp.begin() + i * T * 63);
    if (p.has_object) {
      names.push_back(p.obj_name);
      std::copy(p.obj_trans.begin(), p.obj_trans.end(), ot.begin() + i * T * 3);
      std::copy(p.obj_rot.begin(), p.obj_rot.end(), orr.begin() + i * T * 9);
      for (std::int64_t f = p.frames; f < T; ++f)
        for (int k = 0; k < 3; ++k) orr[(i * T + f) * 9 + 4 * k] = 1.0f;
    }
  }
  set.extras["root_trans"] = NpyArray::from_float32({n, T, 3}, rt.data());
  set.extras["root_orient"] = NpyArray::from_float32({n, T, 3}, ro.data());
  set.extras["body_pose"] = NpyArray::from_float32({n, T, 63}, bp.data());
  if (parsed[0].has_object) {
    set.extras["object_name"] = NpyArray::from_strings({n}, names);
    set.extras["object_trans"] = NpyArray::from_float32({n, T, 3}, ot.data());
    set.extras["object_rot"] = NpyArray::from_float32({n, T, 3, 3}, orr.data());
  }
  validate_motion_set(set, sequences[0].label);
  return set;
}

}  // namespace unihm::baselines
