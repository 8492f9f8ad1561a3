// MDM results dict -> motion set (layout in mdm.hpp).
#include "baselines/mdm.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "io/input_error.hpp"

namespace unihm::baselines {

MotionSet motion_set_from_mdm(const MdmResults& r, const std::string& label) {
  const NpyArray& m = r.motion;
  auto shape = [](const std::vector<std::int64_t>& s) {
    return s.size() == 1 ? fmt::format("({},)", s[0]) : fmt::format("({})", fmt::join(s, ", "));
  };
  if (!m.is_floating())
    throw InputError(label, "motion", fmt::format("wrong dtype: expected float32 or float64, got {}", m.dtype_name()));
  if (m.shape.size() != 4 || (m.shape[1] != kNumJoints && m.shape[1] != kKitJoints) || m.shape[2] != 3)
    throw InputError(label, "motion",
                     fmt::format("wrong shape: expected (N, 22, 3, T) xyz joints (KIT-ML: (N, 21, 3, T)), got {}",
                                 shape(m.shape)));
  const std::int64_t J = m.shape[1];  // 21: a KIT-ML run (generate.py: fps 12.5 for --dataset kit)
  const std::int64_t n = m.shape[0], t = m.shape[3];
  if (n == 0) throw InputError(label, "motion", "no motions (N = 0)");
  if (t == 0) throw InputError(label, "motion", "no frames (T = 0)");
  if (r.num_samples < 1) throw InputError(label, "num_samples", fmt::format("must be >= 1, got {}", r.num_samples));
  if (r.num_repetitions < 1)
    throw InputError(label, "num_repetitions", fmt::format("must be >= 1, got {}", r.num_repetitions));
  if (r.num_samples * r.num_repetitions != n)
    throw InputError(label, "motion",
                     fmt::format("N = {} but num_samples x num_repetitions = {} x {} = {}", n, r.num_samples,
                                 r.num_repetitions, r.num_samples * r.num_repetitions));
  if (!r.lengths.is_integer() && !r.lengths.is_floating())
    throw InputError(label, "lengths", fmt::format("wrong dtype: expected integers, got {}", r.lengths.dtype_name()));
  if (r.lengths.shape != std::vector<std::int64_t>{n})
    throw InputError(label, "lengths", fmt::format("wrong shape: expected ({},), got {}", n, shape(r.lengths.shape)));
  if (!r.text.empty() && static_cast<std::int64_t>(r.text.size()) != n)
    throw InputError(label, "text", fmt::format("{} captions for {} motions", r.text.size(), n));

  MotionSet set;
  set.num_motions = n;
  set.max_frames = t;
  set.fps = J == kKitJoints ? 12.5 : 20.0;
  set.num_joints = static_cast<int>(J);
  set.skeleton = J == kKitJoints ? "kit" : "humanml3d";
  const std::vector<double> len = r.lengths.to_float64();
  for (std::int64_t i = 0; i < n; ++i) {
    const double l = len[static_cast<std::size_t>(i)];
    if (!(l >= 1 && l <= static_cast<double>(t) && l == std::floor(l)))
      throw InputError(label, "lengths", fmt::format("{} is not a whole number of frames in [1, T = {}]", l, t), i);
    set.lengths.push_back(static_cast<std::int64_t>(l));
  }
  const std::vector<float> src = m.to_float32();
  set.joints.resize(src.size());
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t j = 0; j < J; ++j)
      for (std::int64_t c = 0; c < 3; ++c) {
        const float* in = src.data() + ((i * J + j) * 3 + c) * t;
        for (std::int64_t f = 0; f < t; ++f) {
          const bool valid = f < set.lengths[static_cast<std::size_t>(i)];
          if (valid && !std::isfinite(in[f]))
            throw InputError(label, "motion", fmt::format("non-finite value at joint {}, frame {}", j, f), i);
          set.frame(i, f)[j * 3 + c] = std::isfinite(in[f]) ? in[f] : 0.0f;  // padding: kept, NaN/inf -> 0
        }
      }
  // generate.py --unconstrained writes 'unconstrained' for every motion: a placeholder, not a caption
  const bool placeholder = std::all_of(r.text.begin(), r.text.end(), [](const std::vector<std::string>& t) {
    return t.size() == 1 && t[0] == "unconstrained";
  });
  std::size_t k = 0;
  for (const auto& t : r.text) k = std::max(k, t.size());
  if (!placeholder && k > 0) {
    for (auto t : r.text) {
      t.resize(k);
      set.texts.push_back(std::move(t));
    }
    set.texts_flat = k == 1;
  }
  if (r.num_repetitions > 1)
    for (std::int64_t i = 0; i < n; ++i) set.group.push_back(i % r.num_samples);
  validate_motion_set(set, label);
  return set;
}

}  // namespace unihm::baselines
