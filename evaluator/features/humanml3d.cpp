// The HumanML3D motion representation; the steps and conventions are stated in humanml3d.hpp.
#include "evaluator/features/humanml3d.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace unihm {
namespace {

// ---------------------------------------------------------------- small quaternion algebra
struct V3 {
  double x = 0, y = 0, z = 0;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(V3 a) { return std::sqrt(dot(a, a)); }

struct Q {  // (w, x, y, z)
  double w = 1, x = 0, y = 0, z = 0;
};
inline Q mul(Q a, Q b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
inline Q inv(Q q) { return {q.w, -q.x, -q.y, -q.z}; }  // unit quaternions only
inline V3 rot(Q q, V3 v) {                                // q v q^-1
  const V3 u{q.x, q.y, q.z};
  const V3 uv = cross(u, v), uuv = cross(u, uv);
  return v + 2.0 * (q.w * uv + uuv);
}
// Shortest rotation taking direction u to direction v: normalised (|u||v| + u.v, u x v). Opposite
// directions (undefined axis): a half turn about an axis perpendicular to u.
Q between(V3 u, V3 v) {
  const V3 c = cross(u, v);
  Q q{std::sqrt(dot(u, u) * dot(v, v)) + dot(u, v), c.x, c.y, c.z};
  double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (n < 1e-12 * std::max(1.0, dot(u, u))) {
    V3 axis = cross(u, std::abs(u.x) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0});
    axis = (1.0 / norm(axis)) * axis;
    return {0.0, axis.x, axis.y, axis.z};
  }
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}
// Rotation matrix (row-major) of a unit quaternion.
void matrix(Q q, double m[9]) {
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  m[0] = 1 - 2 * (y * y + z * z), m[1] = 2 * (x * y - w * z), m[2] = 2 * (x * z + w * y);
  m[3] = 2 * (x * y + w * z), m[4] = 1 - 2 * (x * x + z * z), m[5] = 2 * (y * z - w * x);
  m[6] = 2 * (x * z - w * y), m[7] = 2 * (y * z + w * x), m[8] = 1 - 2 * (x * x + y * y);
}

constexpr V3 kUp{0, 1, 0};
constexpr V3 kPlusZ{0, 0, 1};

V3 facing(const V3* p, const std::array<int, 4>& face, bool published_hips) {
  const int r_hip = face[0], l_hip = face[1], r_sdr = face[2], l_sdr = face[3];
  const V3 hips = published_hips ? p[l_hip] - p[r_hip] : p[r_hip] - p[l_hip];
  V3 across = hips + (p[r_sdr] - p[l_sdr]);
  across = (1.0 / norm(across)) * across;
  return cross(kUp, across);
}

// Gaussian smoothing along time of (frames) vectors, edge-replicated (scipy mode 'nearest'),
// radius int(4 sigma + 0.5) as scipy's gaussian_filter1d.
void gaussian_smooth(std::vector<V3>& x, double sigma) {
  const int frames = static_cast<int>(x.size());
  const int radius = static_cast<int>(4.0 * sigma + 0.5);
  std::vector<double> w(2 * radius + 1);
  double total = 0;
  for (int k = -radius; k <= radius; ++k) total += w[k + radius] = std::exp(-0.5 * (k / sigma) * (k / sigma));
  for (double& v : w) v /= total;
  std::vector<double> pad(3 * (static_cast<size_t>(frames) + 2 * radius));  // edge-replicated copy
  for (int i = 0; i < frames + 2 * radius; ++i) {
    const V3& v = x[std::clamp(i - radius, 0, frames - 1)];
    pad[3 * i] = v.x, pad[3 * i + 1] = v.y, pad[3 * i + 2] = v.z;
  }
  for (int t = 0; t < frames; ++t) {
    double sx = 0, sy = 0, sz = 0;
    const double* q = &pad[3 * static_cast<size_t>(t)];
    for (int k = 0; k <= 2 * radius; ++k) {
      sx += w[k] * q[3 * k];
      sy += w[k] * q[3 * k + 1];
      sz += w[k] * q[3 * k + 2];
    }
    x[t] = {sx, sy, sz};
  }
}

// Inverse kinematics of (frames, J) positions: quat[t*J + 0] the root (world -> facing, frame 0 the
// identity), quat[t*J + b] the local rotation of the bone ending at b.
void inverse_kinematics(const HumanML3DSkeleton& sk, const std::vector<V3>& p, int frames, bool smooth,
                        double sigma, bool published_hips, std::vector<Q>& quat) {
  const int J = sk.joints;
  std::vector<V3> fwd(frames);
  for (int t = 0; t < frames; ++t) fwd[t] = facing(&p[static_cast<size_t>(t) * J], sk.face_joints, published_hips);
  if (smooth) gaussian_smooth(fwd, sigma);
  quat.assign(static_cast<size_t>(frames) * J, Q{});
  for (int t = 0; t < frames; ++t) {
    const V3 f = (1.0 / norm(fwd[t])) * fwd[t];
    Q root = t == 0 ? Q{} : between(f, kPlusZ);
    const V3* pt = &p[static_cast<size_t>(t) * J];
    Q* qt = &quat[static_cast<size_t>(t) * J];
    qt[0] = root;
    for (const auto& chain : sk.chains) {
      Q R = root;
      for (size_t i = 0; i + 1 < chain.size(); ++i) {
        const int a = chain[i], b = chain[i + 1];
        V3 bone = pt[b] - pt[a];
        bone = (1.0 / norm(bone)) * bone;
        const auto& u = sk.raw_offsets[b];
        const Q g = between(V3{u[0], u[1], u[2]}, bone);
        const Q loc = mul(inv(R), g);
        qt[b] = loc;
        R = mul(R, loc);
      }
    }
  }
}

void forward_kinematics(const HumanML3DSkeleton& sk, const std::vector<Q>& quat, const std::vector<V3>& root_pos,
                        const std::vector<V3>& offsets, int frames, std::vector<V3>& out) {
  const int J = sk.joints;
  out.assign(static_cast<size_t>(frames) * J, V3{});
  for (int t = 0; t < frames; ++t) {
    const Q* qt = &quat[static_cast<size_t>(t) * J];
    V3* pt = &out[static_cast<size_t>(t) * J];
    pt[0] = root_pos[t];
    for (const auto& chain : sk.chains) {
      Q R = qt[0];
      for (size_t i = 1; i < chain.size(); ++i) {
        R = mul(R, qt[chain[i]]);
        pt[chain[i]] = pt[chain[i - 1]] + rot(R, offsets[chain[i]]);
      }
    }
  }
}

double max_abs(const V3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

HumanML3DSkeleton make_skeleton(int joints, std::vector<std::array<double, 3>> raw,
                                std::vector<std::vector<int>> chains, std::array<int, 4> face,
                                std::array<int, 2> left, std::array<int, 2> right, std::array<int, 2> leg,
                                double feet_threshold, double fps, std::vector<std::string> names) {
  HumanML3DSkeleton s;
  s.feet_threshold = feet_threshold;
  s.fps = fps;
  s.names = std::move(names);
  s.joints = joints;
  s.raw_offsets = std::move(raw);
  s.chains = std::move(chains);
  s.face_joints = face;
  s.left_foot = left;
  s.right_foot = right;
  s.leg_joints = leg;
  return s;
}

void check_skeleton(const HumanML3DSkeleton& sk) {
  if (sk.joints < 2 || static_cast<int>(sk.raw_offsets.size()) != sk.joints)
    throw std::invalid_argument("HumanML3D skeleton: raw_offsets must have one row per joint");
  const auto p = sk.parents();
  for (int j = 1; j < sk.joints; ++j)
    if (p[j] < 0) throw std::invalid_argument("HumanML3D skeleton: joint " + std::to_string(j) + " is on no chain");
}

}  // namespace

// ---------------------------------------------------------------- skeletons
std::vector<int> HumanML3DSkeleton::parents() const {
  std::vector<int> p(joints, -1);
  for (const auto& chain : chains)
    for (size_t i = 0; i + 1 < chain.size(); ++i)
      if (chain[i + 1] >= 0 && chain[i + 1] < joints) p[chain[i + 1]] = chain[i];
  return p;
}

const HumanML3DSkeleton& HumanML3DSkeleton::t2m() {
  // HumanML3D's t2m_raw_offsets and chains (verified on 012314: the 6D slice of the published
  // features maps these directions onto the bones to 5e-7).
  static const HumanML3DSkeleton s = make_skeleton(
      22,
      {{0, 0, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0}, {0, -1, 0}, {0, 1, 0},  {0, -1, 0},
       {0, -1, 0}, {0, 1, 0},  {0, 0, 1},  {0, 0, 1},  {0, 1, 0},  {1, 0, 0},  {-1, 0, 0}, {0, 0, 1},
       {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}, {0, -1, 0}},
      {{0, 2, 5, 8, 11}, {0, 1, 4, 7, 10}, {0, 3, 6, 9, 12, 15}, {9, 14, 17, 19, 21}, {9, 13, 16, 18, 20}},
      {2, 1, 17, 16}, {7, 10}, {8, 11}, {5, 8}, 0.002, 20.0,
      {"pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
       "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
       "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist"});
  return s;
}

const HumanML3DSkeleton& HumanML3DSkeleton::kit() {
  // KIT-ML as in HumanML3D's / text-to-motion's paramUtil.py (kit_raw_offsets, kit_kinematic_chain) and
  // scripts/motion_process.py's KIT block (face_joint_indx, fid_l / fid_r, l_idx1 / l_idx2, feet_thre
  // 0.05 on the millimetre-scale positions, 12.5 fps).
  static const HumanML3DSkeleton s = make_skeleton(
      21,
      {{0, 0, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0},  {1, 0, 0},  {0, -1, 0},
       {0, -1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {1, 0, 0},  {0, -1, 0}, {0, -1, 0},
       {0, 0, 1},  {0, 0, 1},  {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {0, 0, 1},  {0, 0, 1}},
      {{0, 11, 12, 13, 14, 15}, {0, 16, 17, 18, 19, 20}, {0, 1, 2, 3, 4}, {3, 5, 6, 7}, {3, 8, 9, 10}},
      {11, 16, 5, 8}, {19, 20}, {14, 15}, {17, 18}, 0.05, 12.5,
      {"root", "spine_lower", "spine_upper", "neck", "head", "right_shoulder", "right_elbow", "right_wrist",
       "left_shoulder", "left_elbow", "left_wrist", "right_hip", "right_knee", "right_ankle", "right_midfoot",
       "right_toe", "left_hip", "left_knee", "left_ankle", "left_midfoot", "left_toe"});
  return s;
}

int humanml3d_feature_dim(int joints) { return 4 + (joints - 1) * 9 + joints * 3 + 4; }

int humanml3d_joints_from_dim(int dim) {
  if (dim < 23 || (dim + 1) % 12 != 0) return -1;
  return (dim + 1) / 12;
}

// ---------------------------------------------------------------- recovery
void recover_from_ric(const float* f, int frames, float* out, int joints) {
  if (frames < 0 || joints < 2) throw std::invalid_argument("recover_from_ric: bad frames or joints");
  const int D = humanml3d_feature_dim(joints);
  double a = 0, rx = 0, rz = 0;  // cumulative half yaw and root x, z
  for (int t = 0; t < frames; ++t) {
    const float* ft = f + static_cast<size_t>(t) * D;
    if (t > 0) {
      const float* fp = ft - D;
      a += fp[0];
      const Q q{std::cos(a), 0, std::sin(a), 0};
      const V3 v = rot(inv(q), V3{fp[1], 0, fp[2]});
      rx += v.x;
      rz += v.z;
    }
    const Q qi = inv(Q{std::cos(a), 0, std::sin(a), 0});
    float* o = out + static_cast<size_t>(t) * joints * 3;
    o[0] = static_cast<float>(rx), o[1] = ft[3], o[2] = static_cast<float>(rz);
    for (int j = 1; j < joints; ++j) {
      const float* r = ft + 4 + (j - 1) * 3;
      const V3 p = rot(qi, V3{r[0], r[1], r[2]});
      o[3 * j + 0] = static_cast<float>(p.x + rx);
      o[3 * j + 1] = static_cast<float>(p.y);
      o[3 * j + 2] = static_cast<float>(p.z + rz);
    }
  }
}

// ---------------------------------------------------------------- extraction
std::vector<float> humanml3d_offsets_from_joints(const float* frame, const HumanML3DSkeleton& sk) {
  check_skeleton(sk);
  const auto par = sk.parents();
  std::vector<float> off(static_cast<size_t>(sk.joints) * 3, 0.0f);
  for (int j = 1; j < sk.joints; ++j) {
    const V3 d{double(frame[3 * j]) - frame[3 * par[j]], double(frame[3 * j + 1]) - frame[3 * par[j] + 1],
               double(frame[3 * j + 2]) - frame[3 * par[j] + 2]};
    const double len = norm(d);
    for (int k = 0; k < 3; ++k) off[3 * j + k] = static_cast<float>(sk.raw_offsets[j][k] * len);
  }
  return off;
}

void features_from_joints(const float* joints, int frames, float* out, const HumanML3DFeatureOptions& opt) {
  const HumanML3DSkeleton& sk = opt.skeleton ? *opt.skeleton : HumanML3DSkeleton::t2m();
  check_skeleton(sk);
  if (frames < 2) throw std::invalid_argument("features_from_joints needs at least 2 frames");
  if (!(opt.smooth_sigma > 0)) throw std::invalid_argument("features_from_joints: smooth_sigma must be > 0");
  const int J = sk.joints, D = humanml3d_feature_dim(J);
  const size_t n = static_cast<size_t>(frames) * J;
  std::vector<V3> p(n);
  for (size_t i = 0; i < n; ++i) p[i] = {joints[3 * i], joints[3 * i + 1], joints[3 * i + 2]};
  auto P = [&](int t, int j) -> V3& { return p[static_cast<size_t>(t) * J + j]; };

  std::vector<Q> quat;
  // 0. uniform skeleton
  if (opt.uniform_skeleton) {
    if (static_cast<int>(opt.target_offsets.size()) != 3 * J)
      throw std::invalid_argument("features_from_joints: uniform_skeleton needs target_offsets of shape (" +
                                  std::to_string(J) + ", 3)");
    std::vector<V3> tgt(J);
    for (int j = 0; j < J; ++j) tgt[j] = {opt.target_offsets[3 * j], opt.target_offsets[3 * j + 1], opt.target_offsets[3 * j + 2]};
    const auto par = sk.parents();
    auto src_len = [&](int j) {
      const auto& u = sk.raw_offsets[j];
      return max_abs(norm(P(0, j) - P(0, par[j])) * V3{u[0], u[1], u[2]});
    };
    const double src_leg = src_len(sk.leg_joints[0]) + src_len(sk.leg_joints[1]);
    const double tgt_leg = max_abs(tgt[sk.leg_joints[0]]) + max_abs(tgt[sk.leg_joints[1]]);
    const double scale = tgt_leg / src_leg;
    std::vector<V3> root(frames);
    for (int t = 0; t < frames; ++t) root[t] = scale * P(t, 0);
    inverse_kinematics(sk, p, frames, false, opt.smooth_sigma, !opt.corrected_ik_facing, quat);
    std::vector<V3> moved;
    forward_kinematics(sk, quat, root, tgt, frames, moved);
    p.swap(moved);
  }
  // 1. floor
  double floor = P(0, 0).y;
  for (const V3& v : p) floor = std::min(floor, v.y);
  // 2. origin
  const V3 origin{P(0, 0).x, floor, P(0, 0).z};
  for (V3& v : p) v = v - origin;
  // 3. initial facing +Z
  {
    V3 f0 = facing(&P(0, 0), sk.face_joints, false);
    f0 = (1.0 / norm(f0)) * f0;
    const Q q0 = between(f0, kPlusZ);
    for (V3& v : p) v = rot(q0, v);
  }
  // 5. inverse kinematics
  inverse_kinematics(sk, p, frames, opt.smooth_forward, opt.smooth_sigma, !opt.corrected_ik_facing, quat);

  const int ric0 = 4, rot0 = ric0 + 3 * (J - 1), vel0 = rot0 + 6 * (J - 1), feet0 = vel0 + 3 * J;
  const int foot[4] = {sk.left_foot[0], sk.left_foot[1], sk.right_foot[0], sk.right_foot[1]};
  const double feet_threshold = opt.feet_threshold < 0 ? sk.feet_threshold : opt.feet_threshold;
  for (int t = 0; t + 1 < frames; ++t) {
    float* o = out + static_cast<size_t>(t) * D;
    const Q r0 = quat[static_cast<size_t>(t) * J], r1 = quat[static_cast<size_t>(t + 1) * J];
    // 6. root
    Q dr = mul(r1, inv(r0));
    if (!opt.legacy_root_sign && dr.w < 0) dr = {-dr.w, -dr.x, -dr.y, -dr.z};
    o[0] = static_cast<float>(std::asin(std::clamp(dr.y, -1.0, 1.0)));
    const V3 lin = rot(r1, P(t + 1, 0) - P(t, 0));
    o[1] = static_cast<float>(lin.x);
    o[2] = static_cast<float>(lin.z);
    o[3] = static_cast<float>(P(t, 0).y);
    // 7. ric, 6D, local velocities
    const V3 root_xz{P(t, 0).x, 0, P(t, 0).z};
    for (int j = 1; j < J; ++j) {
      const V3 r = rot(r0, P(t, j) - root_xz);
      float* d = o + ric0 + 3 * (j - 1);
      d[0] = static_cast<float>(r.x), d[1] = static_cast<float>(r.y), d[2] = static_cast<float>(r.z);
      double m[9];
      matrix(quat[static_cast<size_t>(t) * J + j], m);
      float* s = o + rot0 + 6 * (j - 1);
      s[0] = static_cast<float>(m[0]), s[1] = static_cast<float>(m[3]), s[2] = static_cast<float>(m[6]);
      s[3] = static_cast<float>(m[1]), s[4] = static_cast<float>(m[4]), s[5] = static_cast<float>(m[7]);
    }
    for (int j = 0; j < J; ++j) {
      const V3 v = rot(r0, P(t + 1, j) - P(t, j));
      float* d = o + vel0 + 3 * j;
      d[0] = static_cast<float>(v.x), d[1] = static_cast<float>(v.y), d[2] = static_cast<float>(v.z);
    }
    // 4. foot contacts
    for (int k = 0; k < 4; ++k) {
      const V3 d = P(t + 1, foot[k]) - P(t, foot[k]);
      o[feet0 + k] = dot(d, d) < feet_threshold ? 1.0f : 0.0f;
    }
  }
}

void features_from_joints_batch(const float* joints, std::int64_t count, int max_frames, const std::int64_t* lengths,
                                float* out, const HumanML3DFeatureOptions& opt) {
  const HumanML3DSkeleton& sk = opt.skeleton ? *opt.skeleton : HumanML3DSkeleton::t2m();
  const int J = sk.joints, D = humanml3d_feature_dim(J);
  if (max_frames < 2) throw std::invalid_argument("features_from_joints: motions need at least 2 frames");
  for (std::int64_t i = 0; i < count; ++i)
    if (lengths[i] < 2 || lengths[i] > max_frames)
      throw std::invalid_argument("features_from_joints: length " + std::to_string(lengths[i]) + " of motion " +
                                  std::to_string(i) + " is outside 2.." + std::to_string(max_frames));
  const size_t in_stride = static_cast<size_t>(max_frames) * J * 3;
  const size_t out_stride = static_cast<size_t>(max_frames - 1) * D;
  std::string error;
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t i = 0; i < count; ++i) {
    float* o = out + i * out_stride;
    const int L = static_cast<int>(lengths[i]);
    try {
      features_from_joints(joints + i * in_stride, L, o, opt);
    } catch (const std::exception& e) {
#pragma omp critical
      if (error.empty()) error = "motion " + std::to_string(i) + ": " + e.what();
    }
    std::fill(o + static_cast<size_t>(L - 1) * D, o + out_stride, 0.0f);
  }
  if (!error.empty()) throw std::invalid_argument(error);
}

// ---------------------------------------------------------------- SMPL forward kinematics
const std::array<int, 22> kSmplParents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};

// The SMPL neutral body's 22 body joint rest positions (J_regressor x neutral template, betas = 0,
// T-pose), in metres in SMPL's own frame (y-up, facing +Z, left at +X; the pelvis is not at the
// origin and the floor is not at 0). Rounded to 1e-6 m, as published in public code (two
// independent repositories list the same values, one as absolute positions and one as bone
// offsets). The pelvis is 0.92 m above the foot joints (10, 11); the head joint is 1.50 m above them.
const std::array<float, 66> kSmplNeutralRestJoints = {
    -0.001795f, -0.223333f, 0.028219f,   // 0 pelvis
    0.067725f,  -0.314740f, 0.021404f,   // 1 left hip
    -0.069466f, -0.313855f, 0.023899f,   // 2 right hip
    -0.004328f, -0.114370f, 0.001523f,   // 3 spine1
    0.102001f,  -0.689938f, 0.016908f,   // 4 left knee
    -0.107756f, -0.696424f, 0.015049f,   // 5 right knee
    0.001159f,  0.020810f,  0.002615f,   // 6 spine2
    0.088406f,  -1.087899f, -0.026785f,  // 7 left ankle
    -0.091982f, -1.094839f, -0.027263f,  // 8 right ankle
    0.002616f,  0.073732f,  0.028040f,   // 9 spine3
    0.114764f,  -1.143690f, 0.092503f,   // 10 left foot
    -0.117354f, -1.142983f, 0.096085f,   // 11 right foot
    -0.000162f, 0.287603f,  -0.014817f,  // 12 neck
    0.081461f,  0.195482f,  -0.006050f,  // 13 left collar
    -0.079143f, 0.192565f,  -0.010575f,  // 14 right collar
    0.004990f,  0.352572f,  0.036532f,   // 15 head
    0.172438f,  0.225951f,  -0.014918f,  // 16 left shoulder
    -0.175155f, 0.225116f,  -0.019719f,  // 17 right shoulder
    0.432050f,  0.213179f,  -0.042374f,  // 18 left elbow
    -0.428897f, 0.211787f,  -0.041119f,  // 19 right elbow
    0.681284f,  0.222165f,  -0.043545f,  // 20 left wrist
    -0.684196f, 0.219560f,  -0.046679f,  // 21 right wrist
};

namespace {
// Rodrigues: R = I + sin(th) K + (1 - cos(th)) K^2, K the cross matrix of the unit axis.
void rodrigues(const float* aa, double R[9]) {
  const double x = aa[0], y = aa[1], z = aa[2];
  const double th = std::sqrt(x * x + y * y + z * z);
  if (th < 1e-12) {
    // first order: R = I + [aa]x
    R[0] = 1, R[1] = -z, R[2] = y, R[3] = z, R[4] = 1, R[5] = -x, R[6] = -y, R[7] = x, R[8] = 1;
    return;
  }
  const double kx = x / th, ky = y / th, kz = z / th, s = std::sin(th), c = 1 - std::cos(th);
  R[0] = 1 + c * (kx * kx - 1), R[1] = -s * kz + c * kx * ky, R[2] = s * ky + c * kx * kz;
  R[3] = s * kz + c * kx * ky, R[4] = 1 + c * (ky * ky - 1), R[5] = -s * kx + c * ky * kz;
  R[6] = -s * ky + c * kx * kz, R[7] = s * kx + c * ky * kz, R[8] = 1 + c * (kz * kz - 1);
}
void matmul(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}
}  // namespace

void smpl_joints_from_axis_angle(const float* root_orient, const float* body_pose, const float* root_trans,
                                 int frames, const float* rest_joints, float* out) {
  if (frames < 0) throw std::invalid_argument("smpl_joints_from_axis_angle: negative frame count");
  const float* rest = rest_joints ? rest_joints : kSmplNeutralRestJoints.data();
  double G[22][9], pos[22][3];
  for (int t = 0; t < frames; ++t) {
    rodrigues(root_orient + 3 * t, G[0]);
    for (int k = 0; k < 3; ++k) pos[0][k] = double(rest[k]) + (root_trans ? root_trans[3 * t + k] : 0.0f);
    for (int j = 1; j < 22; ++j) {
      const int p = kSmplParents[j];
      double R[9];
      rodrigues(body_pose + 63 * t + 3 * (j - 1), R);
      matmul(G[p], R, G[j]);
      const double d[3] = {double(rest[3 * j]) - rest[3 * p], double(rest[3 * j + 1]) - rest[3 * p + 1],
                           double(rest[3 * j + 2]) - rest[3 * p + 2]};
      for (int k = 0; k < 3; ++k) pos[j][k] = pos[p][k] + G[p][3 * k] * d[0] + G[p][3 * k + 1] * d[1] + G[p][3 * k + 2] * d[2];
    }
    float* o = out + static_cast<size_t>(t) * 66;
    for (int j = 0; j < 22; ++j)
      for (int k = 0; k < 3; ++k) o[3 * j + k] = static_cast<float>(pos[j][k]);
  }
}

}  // namespace unihm
