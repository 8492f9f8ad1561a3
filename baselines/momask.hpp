#pragma once
// MoMask outputs -> a motion set.
//
// Input layout: the `joints/` folder MoMask's gen_t2m.py writes: `sample{k}_repeat{r}_len{L}.npy`,
// each float (L, 22, 3) xyz joints (metres, y-up, 20 fps; re-exported through MoMask's BVH fit), and
// beside each its foot-IK twin `sample{k}_repeat{r}_len{L}_ik.npy`. One motion per file of the chosen
// variant (plain by default, `ik = true` for the `_ik` files; the other variant's files are skipped),
// ordered by (k, r); `group` = k (so `score --mm` can use the set); lengths = the array's frames,
// which must equal L of the name (a mismatch is an error naming the file). Any other `.npy` in the
// folder is an error (it would otherwise be dropped silently); non-.npy files are ignored.
// Captions (optional): `prompts_file`, the --text_path file given to gen_t2m.py: non-blank line k is
// the prompt of sample k; a trailing `#<integer>` (gen_t2m.py's length field) is removed.
#include <string>

#include "io/motion_set.hpp"

namespace unihm::baselines {

MotionSet convert_momask(const std::string& folder, const std::string& prompts_file = "", bool ik = false);

}  // namespace unihm::baselines
