#pragma once
// MoMask outputs -> a motion set.
//
// Mirrors MoMask's gen_t2m.py __main__ (EricGuo5513/momask-codes): for each repeat r and sample k,
// np.save(<out>/joints/<k>/sample{k}_repeat{r}_len{L}.npy, joint) and the foot-IK twin
// sample{k}_repeat{r}_len{L}_ik.npy, each float (L, 22, 3) xyz joints (metres, y-up, 20 fps;
// re-exported through MoMask's BVH fit). `folder` is <out>/joints/ (its numbered subfolders are read;
// <out> itself, or a flat folder of such files, works too). One motion per file of the chosen variant
// (plain by default, `ik = true` for the `_ik` files; the other variant's files are skipped), ordered
// by (k, r); `group` = k (so `score --mm` can use the set); lengths = the array's frames, which must
// equal L of the name (a mismatch is an error naming the file), and a file in subfolder <j> must be
// sample j. Any other `.npy` is an error (it would otherwise be dropped silently).
// Captions (optional): `prompts_file`, the --text_path file given to gen_t2m.py, parsed as it does:
// line k (every line, blank ones included) is the prompt of sample k, cut at its first '#' (the
// length field: `text#120`, or `text#NA` to let MoMask choose the length). A sample whose prompt is
// blank is an error. KIT runs (21 joints) are not read here.
#include <string>

#include "io/motion_set.hpp"

namespace unihm::baselines {

MotionSet convert_momask(const std::string& folder, const std::string& prompts_file = "", bool ik = false);

}  // namespace unihm::baselines
