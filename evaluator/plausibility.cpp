#include "evaluator/plausibility.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "evaluator/features/humanml3d.hpp"
#include "io/input_error.hpp"

namespace unihm {

namespace {
// KIT-ML's 21 joints at rest in its own units: Guo et al.'s kit_raw_offsets directions (y-up, +z forward)
// times bone lengths for a body of height 1000 (KIT-ML's MMM skeleton is normalised to 1 m and stored
// in millimetres; docs/protocol.md 1.10): limbs from standard anthropometric segment ratios (upper arm
// 0.186 H, forearm 0.146 H, thigh 0.245 H, shank 0.246 H), torso and feet rounded to the MMM model's.
std::vector<float> kit_rest_joints() {
  static const int parents[21] = {-1, 0, 1, 2, 3, 3, 5, 6, 3, 8, 9, 0, 11, 12, 13, 14, 0, 16, 17, 18, 19};
  static const float dir[21][3] = {{0, 0, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0},  {0, 1, 0},  {1, 0, 0},  {0, -1, 0},
                                   {0, -1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {1, 0, 0},  {0, -1, 0}, {0, -1, 0},
                                   {0, 0, 1},  {0, 0, 1},  {-1, 0, 0}, {0, -1, 0}, {0, -1, 0}, {0, 0, 1},  {0, 0, 1}};
  static const float length[21] = {0,  75,  105, 40,  30, 100, 186, 146, 100, 186, 146,
                                    50, 245, 246, 30,  45, 50,  245, 246, 30,  45};
  std::vector<float> rest(21 * 3, 0.0f);
  for (int j = 1; j < 21; ++j)
    for (int c = 0; c < 3; ++c) rest[3 * j + c] = rest[3 * parents[j] + c] + dir[j][c] * length[j];
  return rest;
}

const std::vector<SkeletonSpec>& skeleton_table() {
  static const std::vector<SkeletonSpec> table = {
      {"SMPL 22-joint body (HumanML3D)", 22, std::vector<int>(kSmplParents.begin(), kSmplParents.end()),
       std::vector<float>(kSmplNeutralRestJoints.begin(), kSmplNeutralRestJoints.end()), "m",
       0, 15, {7, 8, 10, 11},
       {{1, 2}, {4, 5}, {7, 8}, {10, 11}, {13, 14}, {16, 17}, {18, 19}, {20, 21}},
       "docs/protocol.md 1.8 order (pelvis, left hip, right hip, spine1, ...)"},
      {"KIT-ML 21-joint body", 21, {-1, 0, 1, 2, 3, 3, 5, 6, 3, 8, 9, 0, 11, 12, 13, 14, 0, 16, 17, 18, 19},
       kit_rest_joints(), "mm", 0, 4, {14, 15, 19, 20},
       {{5, 8}, {6, 9}, {7, 10}, {11, 16}, {12, 17}, {13, 18}, {14, 19}, {15, 20}},
       "docs/protocol.md 1.10 order (root, spine up to the head, right arm, left arm, right leg, left leg)"},
  };
  return table;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// What the checks read of a set, over at most ~4096 frames spread evenly over all motions.
struct SetShape {
  std::vector<double> bone;         // median length per joint (its bone to the parent), NaN for the root
  std::array<double, 3> rise{};     // median head - feet midpoint, per axis
  double pelvis_height = 0;         // median pelvis height above the lowest joint along y
};

SetShape measure(const MotionSet& set, const SkeletonSpec& s) {
  std::int64_t total = 0;
  for (auto l : set.lengths) total += l;
  const std::int64_t stride = std::max<std::int64_t>(1, total / 4096);
  std::vector<std::vector<double>> lengths(s.joints);
  std::array<std::vector<double>, 3> rise;
  std::vector<double> pelvis;
  std::int64_t counter = 0;
  for (std::int64_t i = 0; i < set.num_motions; ++i)
    for (std::int64_t f = 0; f < set.lengths[i]; ++f, ++counter) {
      if (counter % stride) continue;
      const float* p = set.frame(i, f);
      for (int j = 0; j < s.joints; ++j)
        if (s.parents[j] >= 0) {
          const float* a = p + 3 * j;
          const float* b = p + 3 * s.parents[j];
          lengths[j].push_back(std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
        }
      for (int c = 0; c < 3; ++c) {
        double feet = 0;
        for (int j : s.feet) feet += p[3 * j + c];
        rise[c].push_back(p[3 * s.head + c] - feet / static_cast<double>(s.feet.size()));
      }
      float lowest = p[1];
      for (int j = 0; j < s.joints; ++j) lowest = std::min(lowest, p[3 * j + 1]);
      pelvis.push_back(p[3 * s.pelvis + 1] - lowest);
    }
  SetShape out;
  for (int j = 0; j < s.joints; ++j) out.bone.push_back(s.parents[j] < 0 ? NAN : median(lengths[j]));
  for (int c = 0; c < 3; ++c) out.rise[c] = median(rise[c]);
  out.pelvis_height = median(pelvis);
  return out;
}

double rest_bone(const SkeletonSpec& s, int j) {
  const float* a = s.rest.data() + 3 * j;
  const float* b = s.rest.data() + 3 * s.parents[j];
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

double correlation(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
  mx /= static_cast<double>(x.size()), my /= static_cast<double>(y.size());
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    sxy += (x[i] - mx) * (y[i] - my), sxx += (x[i] - mx) * (x[i] - mx), syy += (y[i] - my) * (y[i] - my);
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

// Bone lengths must follow the skeleton's pattern (log lengths correlate) and mirror left/right.
void check_joint_order(const SetShape& m, const SkeletonSpec& s, const std::string& file) {
  std::vector<double> observed, rest;
  for (int j = 0; j < s.joints; ++j)
    if (s.parents[j] >= 0 && m.bone[j] > 0) observed.push_back(std::log(m.bone[j])), rest.push_back(std::log(rest_bone(s, j)));
  if (observed.size() < 2)
    throw InputError(file, "joints", "every bone has zero length (all joints at one point): not a body's joints");
  const double r = correlation(observed, rest);
  double worst = 0;
  for (const auto& [l, rt] : s.mirrored) worst = std::max(worst, std::abs(std::log(m.bone[l] / m.bone[rt])));
  if (r < 0.6 || worst > std::log(1.5))
    throw InputError(file, "joints",
                     fmt::format("bone lengths do not follow the {} (correlation {:.2f} with its bone lengths, left "
                                 "and right bones differ up to {:.0f}%): joint order? the joints must be in {}; "
                                 "--no-plausibility-check scores it anyway",
                                 s.name, r, 100.0 * (std::exp(worst) - 1.0), s.order));
}

// Geometric mean of observed / rest bone lengths, against the unit factors.
void check_units(const SetShape& m, const SkeletonSpec& s, const std::string& file) {
  double sum = 0;
  int n = 0;
  for (int j = 0; j < s.joints; ++j)
    if (s.parents[j] >= 0 && m.bone[j] > 0) sum += std::log(m.bone[j] / rest_bone(s, j)), ++n;
  const double ratio = std::exp(sum / n);
  if (std::abs(std::log(ratio)) < std::log(2.5)) return;
  const std::string height = fmt::format("pelvis median height {:.3g} above the lowest joint, bones {:.3g}x the {}'s "
                                         "({})",
                                         m.pelvis_height, ratio, s.name, s.native_unit);
  for (const char* unit : {"mm", "cm", "m"}) {
    const double expected = metres_per_unit(s.native_unit) / metres_per_unit(unit);
    if (std::abs(std::log(ratio / expected)) < std::log(2.5))
      throw InputError(file, "joints",
                       fmt::format("{}: {}? pass --units {}", height,
                                   std::string(unit) == "mm" ? "millimetres" : std::string(unit) == "cm" ? "centimetres" : "metres",
                                   unit));
  }
  throw InputError(file, "joints", fmt::format("{}: not metres, centimetres or millimetres; rescale the joints to {}",
                                               height, s.native_unit));
}

void check_up_axis(const SetShape& m, const std::string& file) {
  int axis = 0;
  for (int c = 1; c < 3; ++c)
    if (std::abs(m.rise[c]) > std::abs(m.rise[axis])) axis = c;
  if (axis == 1 && m.rise[1] > 0) return;
  const std::string dir = fmt::format("{}{}", m.rise[axis] > 0 ? "+" : "-", "xyz"[axis]);
  const std::string fix = axis == 2 && m.rise[2] > 0 ? "z-up? pass --up z"
                                                     : "the protocol needs y-up: rotate the joints before scoring";
  throw InputError(file, "joints",
                   fmt::format("the head is above the feet along {} (median {:.3g}), not +y: {}", dir, m.rise[axis], fix));
}
}  // namespace

const SkeletonSpec* skeleton_spec(int joints) {
  for (const auto& s : skeleton_table())
    if (s.joints == joints) return &s;
  return nullptr;
}

double metres_per_unit(const std::string& unit, const std::string& key) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  throw InputError("", key, fmt::format("'{}' is not a unit (mm, cm or m)", unit));
}

std::vector<std::string> check_plausibility(const MotionSet& set, const std::string& label,
                                            const PlausibilityOptions& o) {
  const std::string file = set.source.empty() ? label : set.source;
  if (!o.enabled) return {};
  const bool same_skeleton = o.reference_joints == 0 || o.reference_joints == set.num_joints;
  if (o.reference_fps > 0 && same_skeleton && set.fps != o.reference_fps)
    throw InputError(file, "fps",
                     fmt::format("{:g} fps, but the ground truth is {:g} fps: pass --resample to resample it to {:g} "
                                 "fps (linear interpolation of joint positions), or give the set at {:g} fps",
                                 set.fps, o.reference_fps, o.reference_fps, o.reference_fps));
  const SkeletonSpec* spec = skeleton_spec(set.num_joints);
  if (!spec) return {fmt::format("{}: no plausibility table for {} joints; checks other than fps skipped", file, set.num_joints)};
  const SetShape m = measure(set, *spec);
  check_joint_order(m, *spec, file);
  check_units(m, *spec, file);
  check_up_axis(m, file);
  return {};
}

}  // namespace unihm
