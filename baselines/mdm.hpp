#pragma once
// MDM `results.npy` -> a motion set.
//
// Input layout (MDM's sample scripts: np.save of a dict, i.e. a pickle): `motion` float (N, 22, 3, T)
// xyz joints (metres, y-up, 20 fps), `text` a list of N captions, `lengths` (N,) valid frames,
// `num_samples`, `num_repetitions` with N = num_samples * num_repetitions and item index
// rep * num_samples + sample. Pickles are not read in C++: the Python function unihm_eval.convert_mdm
// unpickles with numpy and fills MdmResults; this builds the set: joints (N, T, 22, 3) with
// joints[i, t, j, c] = motion[i, j, c, t], lengths, texts (N,) from `text`, fps 20, and group = the
// sample index when num_repetitions > 1 (the repetitions of one prompt, for `score --mm`). Frames past
// a motion's length are kept as MDM wrote them (non-finite values there become 0). KIT-ML runs
// (sample/generate.py with --dataset kit: n_joints 21, fps 12.5) store (N, 21, 3, T) in KIT-ML's
// millimetre-scale units; they become a skeleton 'kit' set at 12.5 fps.
#include <cstdint>
#include <string>
#include <vector>

#include "io/motion_set.hpp"
#include "io/npy.hpp"

namespace unihm::baselines {

struct MdmResults {
  NpyArray motion;                  // (N, 22, 3, T), KIT-ML (N, 21, 3, T)
  std::vector<std::string> text;    // N captions (empty vector: no texts)
  NpyArray lengths;                 // (N,)
  std::int64_t num_samples = 0;
  std::int64_t num_repetitions = 0;
};

// Every check names `label` (the results.npy path) and the dict key.
MotionSet motion_set_from_mdm(const MdmResults& results, const std::string& label);

}  // namespace unihm::baselines
