#pragma once
// MLD outputs -> a motion set.
//
// Mirrors MLD's demo.py main() (ChenFengYe/motion-latent-diffusion); every file is np.save of
// float xyz joints (metres, y-up, 20 fps), in the samples_<time>/ folder it writes:
// - text prompts (--example): <task>_<len>_batch0_<i>.npy (len, 22, 3) and <task>_<len>_batch0_<i>.txt
//   holding its caption. With --replication R each repetition overwrites these files (the last stays).
// - --allinone: also <task>_<len>_all.npy (N, R, T, 22, 3) holding every repetition, and
//   <task>_<len>_all.txt, the captions written repetition by repetition (R x N lines). When a folder
//   has an _all.npy, only the _all files are read (the per-sample files duplicate the last
//   repetition); items n * R + r, group = n, texts = line n, lengths = T.
// - --task text_motion / reconstrucion: <task>_<len>_batch<b>_<i>_<rep>.npy (len, 22, 3), its caption
//   <...>.txt, and the ground truth <...>_ref.npy (skipped: not a generated motion).
// - --task random_sampling: random_<len>_<i>.npy, no captions.
// Order: MLD's index, (task, batch, i, rep) by number; group = the ordinal of (task, batch, i) when a
// folder has more than one repetition. A folder whose names are not all MLD's is read in file-name
// order (one <name>.npy per motion, (T, 22, 3)). `folder` may also be an _all.npy file.
// Captions: `captions_file` with lines "name<TAB>caption" (names are file stems; lines naming no
// motion are skipped and counted), or the .txt files MLD writes (see attach_captions in
// joint_sequences.hpp). KIT runs (21 joints, 12.5 fps) are not read here.
#include <string>

#include "io/motion_set.hpp"

namespace unihm::baselines {

// `note` (when given) receives a line saying what was skipped, or "".
MotionSet convert_mld(const std::string& folder, const std::string& captions_file = "", std::string* note = nullptr);

}  // namespace unihm::baselines
