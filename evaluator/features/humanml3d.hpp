#pragma once
// The HumanML3D motion representation (Guo et al. 2022, docs/protocol.md 1.8): recovery of joints from
// the (T, 12 J - 1) features, the published feature extraction from joints, and SMPL forward
// kinematics from axis-angle parameters. All arithmetic is in double; inputs and outputs float32.
//
// Feature layout for J joints (J = 22: 263 dims; KIT J = 21: 251 dims), per frame t:
//   [0]                     root yaw increment, HALF angle: asin of the y part of r_{t+1} r_t^-1
//   [1:3]                   root velocity (x, z) from t to t+1, in the facing frame of t+1
//   [3]                     root height y at t
//   [4 : 4+3(J-1)]          joints 1..J-1 minus root x,z, rotated into the facing frame of t ("ric")
//   [.. +6(J-1)]            6D rotations of joints 1..J-1: first two columns of the local rotation
//                           matrix, (R00, R10, R20, R01, R11, R21)
//   [.. +3J]                joint velocities from t to t+1, in the facing frame of t
//   [last 4]                foot contacts of left foot joints (7, 10), then right (8, 11); KIT:
//                           left (19, 20), then right (14, 15)
// r_t is the root quaternion world -> facing frame (it maps the facing direction to +Z).
//
// features_from_joints performs exactly these steps, in this order, on (T, J, 3) joints:
//   0. optional (options.uniform_skeleton, OFF by default): retarget to the target offsets as the
//      HumanML3D pipeline does (with the offsets of its example 000021): scale the root trajectory
//      by the ratio of the leg lengths (bones ending at leg_joints), inverse kinematics (unsmoothed
//      facing), forward kinematics with the target offsets. Generated motions are usually already on
//      the HumanML3D skeleton, hence off by default. Target offsets are HumanML3D's: raw direction
//      x bone length (humanml3d_offsets_from_joints makes them from one rest frame).
//   1. floor: subtract the minimum y over all frames and joints.
//   2. origin: subtract the root x, z of frame 0 from every joint of every frame.
//   3. initial facing: rotate about +y so that up x across points to +Z, across = normalised
//      (right hip - left hip) + (right shoulder - left shoulder) of frame 0 (joints 2-1, 17-16).
//   4. foot contacts: per frame t < T-1 and foot joint, |p_{t+1} - p_t|^2 (x, y, z summed) <
//      feet_threshold (the skeleton's: 0.002 m^2 HumanML3D, 0.05 KIT in its own millimetre-scale
//      units, as the reference preprocessing passes them), as 1 / 0.
//   5. inverse kinematics: facing per frame = up x across with the published IK's across
//      (LEFT hip - right hip) + (right shoulder - left shoulder) (HumanML3D issues #107/#112: its
//      variable names swap the hips; `corrected_ik_facing` uses right - left for both), Gaussian
//      smoothed over time (sigma 20 frames, radius 80, edge-replicated, as scipy's gaussian_filter1d
//      mode 'nearest') when smooth_forward, normalised; root r_t = shortest rotation facing -> +Z,
//      with r_0 forced to the identity (as published). Along each chain, starting from r_t for every
//      chain (also the arm chains starting at joint 9, as published), the local rotation of the bone
//      ending at b is R^-1 q(u_b -> bone direction), u_b the raw offset direction, then R <- R local.
//   6. root data: yaw increment (sign-fixed: the product r_{t+1} r_t^-1 is taken with w >= 0 before
//      asin, HumanML3D issue #156; set legacy_root_sign for the published arcsin of the raw product,
//      which is wrong when the facing crosses -Z), root velocity in the facing frame of t+1, root y.
//   7. ric, 6D, local velocities as in the layout; rows 0..T-2 (the last frame has no velocity).
// recover_from_ric(features_from_joints(J)) == the normalised J[0..T-2] (steps 1-3) within float
// rounding. The published features of a T-frame motion have T-1 rows; re-extracting them from the
// recovered T-1 frames loses the last frame, which changes the smoothed facing within 80 frames of
// the end (tests/test_humanml3d_parity.py measures it on 012314).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace unihm {

// A skeleton as the HumanML3D representation sees it.
struct HumanML3DSkeleton {
  int joints = 0;
  std::vector<std::array<double, 3>> raw_offsets;  // unit direction of the bone ending at each joint
  std::vector<std::vector<int>> chains;            // kinematic chains, each from its first joint
  std::array<int, 4> face_joints{};                // right hip, left hip, right shoulder, left shoulder
  std::array<int, 2> left_foot{}, right_foot{};    // foot-contact joints (features: left then right)
  std::array<int, 2> leg_joints{};                 // bones ending here set the uniform-skeleton scale
  double feet_threshold = 0.002;                   // foot-contact threshold of its preprocessing
  double fps = 20.0;                               // frame rate of the dataset
  std::vector<std::string> names;                  // one per joint, in order
  std::vector<int> parents() const;                // from the chains; -1 for the root

  static const HumanML3DSkeleton& t2m();  // HumanML3D, 22 SMPL joints (docs/protocol.md 1.8)
  // KIT-ML, 21 joints (docs/protocol.md 1.10), millimetre-scale positions, 12.5 fps. Order (sides as
  // the T2M preprocessing assigns them, face_joint_indx / fid_r / fid_l):
  //   0 root, 1 spine_lower, 2 spine_upper, 3 neck (the arm chains start here), 4 head,
  //   5 right_shoulder, 6 right_elbow, 7 right_wrist, 8 left_shoulder, 9 left_elbow, 10 left_wrist,
  //   11 right_hip, 12 right_knee, 13 right_ankle, 14 right_midfoot, 15 right_toe,
  //   16 left_hip, 17 left_knee, 18 left_ankle, 19 left_midfoot, 20 left_toe.
  // Chains [0,11..15] [0,16..20] [0,1,2,3,4] [3,5,6,7] [3,8,9,10]. (The KIT database's MMM marker
  // codes, root BP BT BLN BUN LS LE LW RS RE RW LH LK LA LMrot LF RH RK RA RMrot RF, label 5-7 and
  // 11-15 "L": the features only depend on the indices.)
  static const HumanML3DSkeleton& kit();
};

// 4 + 9 (J - 1) + 3 J + 4 = 12 J - 1 (263 for 22 joints, 251 for 21).
int humanml3d_feature_dim(int joints);
// J for a feature size, or -1 when `dim` is not 12 J - 1 with J >= 2.
int humanml3d_joints_from_dim(int dim);

// (frames, 12 J - 1) -> (frames, J, 3), docs/protocol.md 1.8: a_0 = 0, a_t = sum_{k<t} f[k,0];
// q_t = (cos a_t, 0, sin a_t, 0); root velocity v_0 = 0, v_t = q_t^-1 (f[t-1,1], 0, f[t-1,2]);
// root x, z = cumulative sums of v; root y = f[t,3]; joint j = q_t^-1 ric_j + (root x, 0, root z).
void recover_from_ric(const float* features, int frames, float* joints_out, int joints = 22);

struct HumanML3DFeatureOptions {
  double feet_threshold = -1.0;    // squared displacement per frame; < 0: the skeleton's (0.002 / 0.05)
  bool smooth_forward = true;      // Gaussian-smoothed facing for the root rotation (published)
  double smooth_sigma = 20.0;      // frames
  bool corrected_ik_facing = false;  // true: right - left hips in step 5 (not the published data)
  bool legacy_root_sign = false;   // true: the published asin without the w >= 0 fix (issue #156)
  bool uniform_skeleton = false;   // step 0
  std::vector<float> target_offsets;  // (J, 3) for uniform_skeleton
  const HumanML3DSkeleton* skeleton = nullptr;  // nullptr: t2m
};

// (frames, J, 3) global joints (metres, y-up) -> (frames - 1, 12 J - 1). frames >= 2; throws
// std::invalid_argument on bad sizes or options.
void features_from_joints(const float* joints, int frames, float* features_out,
                          const HumanML3DFeatureOptions& options = {});

// Many motions: joints (count, max_frames, J, 3), lengths[i] valid frames (>= 2) ->
// features (count, max_frames - 1, D), rows past lengths[i] - 1 zero. OpenMP over motions.
void features_from_joints_batch(const float* joints, std::int64_t count, int max_frames,
                                const std::int64_t* lengths, float* features_out,
                                const HumanML3DFeatureOptions& options = {});

// HumanML3D's offsets of one rest frame (J, 3): raw_offsets[j] x |p_j - p_parent(j)| (offset 0 = 0).
std::vector<float> humanml3d_offsets_from_joints(const float* frame,
                                                 const HumanML3DSkeleton& skeleton = HumanML3DSkeleton::t2m());

// ---------------------------------------------------------------- SMPL forward kinematics
// Parents of the 22 SMPL body joints (docs/protocol.md 1.8 order).
extern const std::array<int, 22> kSmplParents;
// Default rest joints (22 x 3, metres, SMPL's own frame: y-up, facing +Z, pelvis at y = -0.22): the
// SMPL neutral template's joints (J_regressor applied to the template with zero betas, T-pose), as
// published in public code; see humanml3d.cpp.
extern const std::array<float, 66> kSmplNeutralRestJoints;

// root_orient (frames, 3), body_pose (frames, 63) axis-angle (Rodrigues) of joints 1..21 relative
// to their parents, root_trans (frames, 3) SMPL's `transl` (added after posing: the pelvis lands at
// rest[0] + root_trans). rest_joints (22, 3) or nullptr for kSmplNeutralRestJoints. Out (frames, 22, 3):
// G_0 = R_0, G_j = G_parent R_j; p_0 = rest_0 + trans; p_j = p_parent + G_parent (rest_j - rest_parent).
void smpl_joints_from_axis_angle(const float* root_orient, const float* body_pose, const float* root_trans,
                                 int frames, const float* rest_joints, float* joints_out);

}  // namespace unihm
