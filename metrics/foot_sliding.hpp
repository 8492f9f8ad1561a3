#pragma once
// CHOIS foot sliding (docs/protocol.md 3) over the 22 SMPL joints, with the floor estimated from static
// toe heights as the public code does (HuMoR's determine_floor_height): toe frames moving less than
// 0.005 m per frame (3-D, the last speed repeated) are static; their heights (both toes pooled) are
// clustered with 1-D DBSCAN (eps 0.005 m, 3 samples, noise kept as its own group, as np.unique of the
// labels does) and the floor is the smallest group median; no static frame -> floor 0.
// Sliding per joint: for frames f < T-1 with height h_f < H (ankles 7/8: 0.08 m, toes 10/11: 0.04 m)
// add |d_f (2 - 2^(h_f / H))|, d_f the horizontal displacement f -> f+1; divide by T, times 1000;
// mean over the four joints. Unit: millimetres per frame (CHOIS's table prints it as "cm").
#include "metrics/matrix_types.hpp"

namespace unihm {

struct FootSlidingOptions {
  int up_axis = 1;               // y-up world (unihm-eval); CHOIS's z-up data: 2
  bool estimate_floor = true;    // false: floor_height below is used as is
  float floor_height = 0.0f;
  float static_speed = 0.005f;   // m per frame
  float cluster_eps = 0.005f;    // m
  int cluster_min_samples = 3;
};

// joints: (T, 66) = (T, 22, 3) flattened, metres. Throws std::invalid_argument on a bad shape.
double floor_height_from_toes(const ConstRowsF& joints, const FootSlidingOptions& options = {});
// Millimetres per frame (see above). 0 for T < 2.
double foot_sliding(const ConstRowsF& joints, const FootSlidingOptions& options = {});

}  // namespace unihm
