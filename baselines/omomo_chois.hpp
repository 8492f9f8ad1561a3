#pragma once
// OMOMO / CHOIS human-object sequences -> a motion set.
//
// Mirrors (read in the public repositories lijiaman/omomo_release and lijiaman/chois_release):
// - OMOMO's dataset file {train,test}_diffusion_manip_seq_joints24.p, a joblib.dump of
//   {index: sequence dict}, read by manip/data/hand_foot_dataset.py HandFootManipDataset.__init__ /
//   cal_normalize_data_input (joblib is read by bindings/restricted_unpickler.hpp; items in index order).
//   A sequence dict has seq_name, betas, gender, trans (T,3), root_orient (T,3), pose_body (T,63),
//   rest_offsets (24|22,3), trans2joint (3,), obj_trans (T,3,1), obj_rot (T,3,3), obj_scale (T,),
//   obj_com_pos, and for mop / vacuum also obj_bottom_trans (T,3,1), obj_bottom_rot, obj_bottom_scale.
//   There is no obj_name: as the loader does, it is seq_name.split("_")[1].
// - CHOIS's generated results, trainer_chois.py Trainer.cond_sample_res: np.savez(<seq_name>.npz,
//   seq_name=, global_jpos=(T, 24, 3)) in res_npz_files/, and its captions, json.dump({"text": ...})
//   into text_json_files/<seq_name>_<object>_sidx_<s>_eidx_<e>_sample_cnt_<k>.json; OMOMO's own
//   annotations omomo_text_anno_json_data/<seq_name>.json hold {seq_name: text}.
// Keys read (others, e.g. betas, gender, obj_com_pos, are ignored):
//   trans, root_orient, pose_body ((T,63) or (T,21,3))       body parameters, z-up world, metres
//   rest_offsets, trans2joint                                 the subject's own skeleton (optional)
//   global_jpos (T,24,3) or (T,22,3)                          joints instead of body parameters (CHOIS)
//   obj_name or seq_name; obj_rot (T,3,3), obj_trans (T,3)|(T,3,1), obj_scale (T,)|(1,)|()
//   obj_bottom_rot, obj_bottom_trans, obj_bottom_scale        the second part of mop / vacuum
// 30 fps. An object part is placed as world = s R v + t (docs/protocol.md 3), v in its mesh file.
//
// Joints: with rest_offsets and trans2joint, OMOMO's process_window_data / quat_fk_torch: joint j at
// the parent's position plus the parent's global rotation times rest_offsets[j], the pelvis at
// trans - trans2joint; the 24 joints' first 22 are SMPL's body joints (22, 23 are the index fingers).
// Without them, the default SMPL neutral rest skeleton (smpl_joints_from_axis_angle), an approximation.
// With global_jpos, its first 22 joints.
// Conversion z-up -> y-up by C = rotation of -90 deg about x, (x, y, z) -> (x, z, -y) (floor z = 0 ->
// y = 0): joints' = C joints; root_orient' = C R_root; root_trans' = C pelvis - J0, J0 the neutral rest
// pelvis (so smpl_joints_from_axis_angle(root_orient', body_pose, root_trans') puts the pelvis where
// the file does, exactly so with the neutral skeleton); body_pose unchanged; object_trans' = C t;
// object_rot' = C R (maps the mesh file's untouched vertices into the y-up world).
// Scale: a scale constant over a sequence (within 1e-4) is written as object_scale (N,); one that
// varies is an error naming the file and frame, unless fold_scale (object_rot' = s C R, no longer a
// rotation, world' = object_rot' v + object_trans').
// Two-part objects: object_* is the top part (OMOMO's <name>_cleaned_simplified_top.obj) and
// object_bottom_name = "<name>_bottom", object_bottom_trans, object_bottom_rot, object_bottom_scale
// the bottom part; "" and identity for one-part objects of the same set.
// Captions: with a captions folder, each sequence's texts come from <seq_name>.json ({seq_name: text}
// or {"text": text}) or the CHOIS files named <seq_name>_<object>_sidx_*.json (every match, sorted);
// a sequence without one is an error naming it.
// Extras written: root_trans, root_orient, body_pose (not for global_jpos sequences), and with
// objects object_name, object_trans, object_rot, object_scale. Frames past a length are 0
// (rotations: the identity).
#include <string>
#include <vector>

#include "io/motion_set.hpp"
#include "io/npz.hpp"

namespace unihm::baselines {

struct HoiSequence {
  std::string label;               // the file (and index), for errors
  NpzArchive arrays;               // the keys above (others are ignored)
  std::vector<std::string> texts;  // captions (attach_hoi_captions), may be empty
};

struct HoiOptions {
  bool fold_scale = false;
};

HoiSequence load_hoi_npz(const std::string& path);
// seq_name of a sequence: the seq_name key, else the file name's stem.
std::string hoi_sequence_name(const HoiSequence& s);
// Fills each sequence's texts from the json files of `folder` (layouts above).
void attach_hoi_captions(std::vector<HoiSequence>& sequences, const std::string& folder);
MotionSet convert_omomo_chois(const std::vector<HoiSequence>& sequences, const HoiOptions& options = {});

// (x, y, z) z-up -> (x, z, -y) y-up, for one point.
void z_up_to_y_up(const float* in, float* out);

}  // namespace unihm::baselines
