#pragma once
// T2M-GPT outputs -> a motion set.
//
// Mirrors T2M-GPT's utils/eval_trans.py evaluation_transformer_test (Mael-zys/T2M-GPT) with savenpy:
// np.save(<out_dir>/<name>_pred.npy, pred_xyz) for the first of its 30 draws, float (1, T, 22, 3) xyz
// joints (metres, y-up, HumanML3D's skeleton, 20 fps; recover_from_ric of the decoded features), and
// beside it the ground truth <name>_gt.npy (skipped here). One motion per _pred file, ordered by file
// name (the test loader's batches are shuffled, so there is no other order to keep); joints
// zero-padded to the longest, lengths = T of each file. Other files are ignored.
// Captions (optional): `captions_file` with lines "name<TAB>caption", e.g. the whole test split:
// names without a _pred file are skipped and counted in `note`, a motion without a caption is an
// error; or `<name>.txt` beside each `<name>_pred.npy` (each non-blank line one caption); see
// attach_captions in joint_sequences.hpp. KIT runs (21 joints) are not read here.
#include <string>

#include "io/motion_set.hpp"

namespace unihm::baselines {

// `note` (when given) receives a line saying what was skipped, or "".
MotionSet convert_t2m_gpt(const std::string& folder, const std::string& captions_file = "",
                          std::string* note = nullptr);

}  // namespace unihm::baselines
