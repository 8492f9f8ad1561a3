#pragma once
// `--dataset`: the reference scripts' per-dataset settings (text-to-motion utils/get_opt.py,
// networks/evaluator_wrapper.py, data/dataset.py; docs/protocol.md 1.10) and the check that every set
// of a run follows the dataset's skeleton. Other labels are free text, recorded and not checked.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "evaluator/protocol.hpp"
#include "io/motion_set.hpp"

namespace unihm {

struct DatasetDefaults {
  std::string name;      // "humanml3d" or "kit" (the label recorded)
  std::string skeleton;  // the motion-set skeleton it needs
  int joints = 22;
  double fps = 20.0;
  int feature_dim = 263;           // dim_pose of the evaluator
  int max_motion_length = 196;     // evaluator batches are zero-padded to this
  int unit_length = 4;             // crop unit
  std::int64_t min_frames = 40;    // the dataset keeps min_frames <= T < 200
};

// "humanml3d" (also "t2m", "HumanML3D") or "kit" (also "kit-ml", "KIT-ML"); nullopt for other labels.
std::optional<DatasetDefaults> dataset_defaults(const std::string& label);

// The label to record for `label` ("kit" for KIT-ML's names, and for "" when the ground truth is a
// KIT-ML set; other labels unchanged). For a known dataset every set must have its skeleton (KIT-ML:
// and 12.5 fps), otherwise an InputError naming the set and the fix; a KIT-ML set against a HumanML3D
// ground truth is refused whatever the label. Sets the crop unit of `settings`.
std::string apply_dataset(const std::string& label, const MotionSet& ground_truth,
                          const std::vector<ModelInput>& models, ProtocolSettings& settings);

}  // namespace unihm
