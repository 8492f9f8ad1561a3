#pragma once
// OMOMO / CHOIS human-object sequences -> a motion set.
//
// Input layout: one sequence per file, a .npz (read here) or an np.save'd dict .npy (a pickle: read by
// the Python function unihm_eval.convert_omomo_chois, which fills HoiSequence). Keys accepted (others,
// e.g. betas, gender, seq_name, trans2joint, obj_com_pos, are ignored):
//   trans (T, 3)           SMPL-X `transl`, z-up world, metres          required
//   root_orient (T, 3)     global orientation, axis-angle                required
//   pose_body (T, 63)      or (T, 21, 3): body joints 1..21, axis-angle  required
//   obj_name               a string (scalar or (1,))      } these three together, or none
//   obj_rot (T, 3, 3)      object rotation matrices       }
//   obj_trans (T, 3)       or (T, 3, 1)                   }
//   obj_scale (T,), (1,) or a scalar (default 1)
// 30 fps. The object is placed as world = s R v + t (docs/protocol.md 3), v in the object's own mesh file.
//
// Conversion z-up -> y-up by C = rotation of -90 deg about x, (x, y, z) -> (x, z, -y) (floor z = 0 ->
// y = 0): joints' = C joints; root_orient' = C R_root (an orientation: body frame -> world);
// root_trans' = C (J0 + trans) - J0, J0 the rest pelvis, so smpl_joints_from_axis_angle(root_orient',
// body_pose, root_trans') gives joints' again; body_pose unchanged (local rotations). object_trans' =
// C t; object_rot' = C R (an orientation: it maps the mesh file's vertices, untouched, into the y-up
// world: world' = s object_rot' v + object_trans'; a mesh converted to y-up as well would need
// C R C^T instead).
// Body joints: SMPL forward kinematics (smpl_joints_from_axis_angle) with the default SMPL neutral rest
// skeleton: an approximation of SMPL-X's first 22 joints (betas and SMPL-X's own rest joints ignored).
// Scale: the motion-set schema has no scale key, so by default every obj_scale must be 1 (within 1e-4;
// otherwise an error naming the file and obj_scale); with fold_scale, object_rot' = s C R (no longer a
// rotation, but world' = object_rot' v + object_trans' holds).
// Extras written: root_trans, root_orient, body_pose, and with objects object_name, object_trans,
// object_rot. Frames past a sequence's length are 0 (object_rot: the identity).
#include <string>
#include <vector>

#include "io/motion_set.hpp"
#include "io/npz.hpp"

namespace unihm::baselines {

struct HoiSequence {
  std::string label;   // the file, for errors
  NpzArchive arrays;   // the keys above (others are ignored)
};

struct HoiOptions {
  bool fold_scale = false;
};

HoiSequence load_hoi_npz(const std::string& path);
MotionSet convert_omomo_chois(const std::vector<HoiSequence>& sequences, const HoiOptions& options = {});

// (x, y, z) z-up -> (x, z, -y) y-up, for one point.
void z_up_to_y_up(const float* in, float* out);

}  // namespace unihm::baselines
