#include "evaluator/set_conversion.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "evaluator/plausibility.hpp"
#include "io/input_error.hpp"

namespace unihm {

namespace {
// Extras that hold one value per motion and so survive any of the conversions.
bool per_motion(const std::string& key) { return key == "object_name" || key == "scene_name" || key == "object_scale"; }

void refuse_per_frame_extras(const MotionSet& set, const std::string& label, const std::string& flag) {
  for (const auto& [key, array] : set.extras)
    if (!per_motion(key))
      throw InputError(set.source.empty() ? label : set.source, key,
                       fmt::format("{} converts joints only, and this set also has per-frame '{}': convert the set "
                                   "where it was made",
                                   flag, key));
}
}  // namespace

MotionSet resample_motion_set(const MotionSet& set, double fps) {
  MotionSet out = set;
  const double step = set.fps / fps;  // source frames per target frame
  out.fps = fps;
  out.max_frames = 1;
  for (std::int64_t i = 0; i < set.num_motions; ++i)
    out.lengths[i] = static_cast<std::int64_t>(std::floor((set.lengths[i] - 1) / step + 1e-9)) + 1;
  if (!out.lengths.empty()) out.max_frames = *std::max_element(out.lengths.begin(), out.lengths.end());
  const int values = static_cast<int>(set.num_joints) * 3;  // per frame: 22 joints (HumanML3D), 21 (KIT-ML)
  out.joints.assign(static_cast<std::size_t>(set.num_motions * out.max_frames * values), 0.0f);
  for (std::int64_t i = 0; i < set.num_motions; ++i)
    for (std::int64_t k = 0; k < out.lengths[i]; ++k) {
      const double s = k * step;
      const std::int64_t f0 = std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(s)), set.lengths[i] - 1);
      const std::int64_t f1 = std::min<std::int64_t>(f0 + 1, set.lengths[i] - 1);
      const double w = s - static_cast<double>(f0);
      const float* a = set.frame(i, f0);
      const float* b = set.frame(i, f1);
      float* o = out.frame(i, k);
      for (int c = 0; c < values; ++c) o[c] = static_cast<float>((1.0 - w) * a[c] + w * b[c]);
    }
  return out;
}

void convert_motion_set(MotionSet& set, const SetConversion& c, const std::string& label) {
  if (c.up != "y" && c.up != "z") throw InputError("", "--up", fmt::format("'{}' is not an up axis (y or z)", c.up));
  if (!c.units.empty()) {
    const SkeletonSpec* spec = skeleton_spec(static_cast<int>(set.num_joints));
    const double factor = metres_per_unit(c.units) / metres_per_unit(spec ? spec->native_unit : "m");
    if (factor != 1.0) {
      refuse_per_frame_extras(set, label, "--units");
      for (float& v : set.joints) v = static_cast<float>(v * factor);
    }
  }
  if (c.up == "z") {
    refuse_per_frame_extras(set, label, "--up");
    for (std::size_t k = 0; k + 2 < set.joints.size(); k += 3) {
      const float y = set.joints[k + 1];
      set.joints[k + 1] = set.joints[k + 2];
      set.joints[k + 2] = -y;
    }
  }
  if (c.resample_fps > 0 && set.fps != c.resample_fps) {
    refuse_per_frame_extras(set, label, "--resample");
    set = resample_motion_set(set, c.resample_fps);
  }
}

}  // namespace unihm
