#pragma once
// MLD outputs -> a motion set.
//
// Input layout (assumed from MLD's demo/sample script): a folder of `<name>.npy`, each float
// (T, 22, 3) xyz joints (metres, y-up, 20 fps), one motion per file, ordered by file name; joints
// zero-padded to the longest, lengths = T of each file. Every `.npy` in the folder must be a motion.
// Captions (optional): `captions_file` with lines "name<TAB>caption", or the `<name>.txt` MLD's demo
// writes beside each `<name>.npy` (each non-blank line one caption); see attach_captions in
// joint_sequences.hpp.
#include <string>

#include "io/motion_set.hpp"

namespace unihm::baselines {

MotionSet convert_mld(const std::string& folder, const std::string& captions_file = "");

}  // namespace unihm::baselines
