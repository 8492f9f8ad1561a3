#pragma once
// T2M-GPT outputs -> a motion set.
//
// Input layout: a folder of `<name>_pred.npy`, each float (1, T, 22, 3) xyz joints (metres, y-up,
// HumanML3D's skeleton, 20 fps), as T2M-GPT's sampling writes them. One motion per file, ordered by
// file name; joints zero-padded to the longest, lengths = T of each file. Other files are ignored.
// Captions (optional): `captions_file` with lines "name<TAB>caption", or `<name>.txt` beside each
// `<name>_pred.npy` (each non-blank line one caption); see attach_captions in joint_sequences.hpp.
#include <string>

#include "io/motion_set.hpp"

namespace unihm::baselines {

MotionSet convert_t2m_gpt(const std::string& folder, const std::string& captions_file = "");

}  // namespace unihm::baselines
