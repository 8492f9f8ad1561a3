"""KIT-ML for the numpy references (docs/protocol.md 1.10), written from the reference code's constants
(text-to-motion utils/paramUtil.py kit_raw_offsets / kit_kinematic_chain, scripts/motion_process.py's
KIT block), plus a generator of non-trivial synthetic 21-joint motions at KIT-ML's scale.

The representation itself is tests/reference/humanml3d.py with `sk=KIT`.
"""
import numpy as np

from reference import humanml3d as hml

JOINTS = 21
FEATURE_DIM = 251
FPS = 12.5

KIT_RAW_OFFSETS = np.array(
    [[0, 0, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, -1, 0], [0, -1, 0], [-1, 0, 0],
     [0, -1, 0], [0, -1, 0], [1, 0, 0], [0, -1, 0], [0, -1, 0], [0, 0, 1], [0, 0, 1], [-1, 0, 0], [0, -1, 0],
     [0, -1, 0], [0, 0, 1], [0, 0, 1]], dtype=np.float64)
KIT_CHAINS = [[0, 11, 12, 13, 14, 15], [0, 16, 17, 18, 19, 20], [0, 1, 2, 3, 4], [3, 5, 6, 7], [3, 8, 9, 10]]
# motion_process.py: face_joint_indx = [11, 16, 5, 8] (r_hip, l_hip, sdr_r, sdr_l),
# fid_r = [14, 15], fid_l = [19, 20], l_idx1, l_idx2 = 17, 18, process_file(..., 0.05)
KIT = hml.Skeleton(KIT_RAW_OFFSETS, KIT_CHAINS, 11, 16, 5, 8, [19, 20], [14, 15], [17, 18], 0.05)

# The named joints the weight-free geometric features read, at their SMPL index (tests/reference/
# motion_features.py is written on SMPL indices): SMPL index -> KIT joint.
SMPL_SLOTS = {0: 0, 1: 16, 2: 11, 4: 17, 5: 12, 7: 18, 8: 13, 10: 20, 11: 15, 12: 3, 15: 4,
              16: 8, 17: 5, 18: 9, 19: 6, 20: 10, 21: 7}


def as_smpl_slots(joints):
    """(L, 21, 3) KIT joints -> (L, 22, 3) with the named joints at their SMPL indices (others 0)."""
    j = np.asarray(joints)
    out = np.zeros(j.shape[:-2] + (22, 3), j.dtype)
    for smpl, kit in SMPL_SLOTS.items():
        out[..., smpl, :] = j[..., kit, :]
    return out


# A rest pose facing +Z, y-up, at KIT-ML's millimetre scale (the pelvis ~0.56 k units above the floor as in
# the evaluator's mean); right side (joints 5-7, 11-15) at -X.
REST = np.array([
    [0, 560, 0], [0, 636, 7], [0, 743, -4], [0, 782, 4], [0, 803, 20],
    [-97, 782, 4], [-112, 650, -5], [-118, 530, 8],
    [97, 782, 4], [112, 650, -5], [118, 530, 8],
    [-45, 560, 0], [-76, 341, 20], [-89, 124, -25], [-93, 100, -5], [-100, 85, 30],
    [45, 560, 0], [76, 341, 20], [89, 124, -25], [93, 100, -5], [100, 85, 30]], dtype=np.float64)
PARENTS = [-1] * JOINTS
for _chain in KIT_CHAINS:
    for _a, _b in zip(_chain[:-1], _chain[1:]):
        PARENTS[_b] = _a


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(np.shape(a) + (3, 3))
    R[..., 0, 0] = 1
    R[..., 1, 1], R[..., 1, 2], R[..., 2, 1], R[..., 2, 2] = c, -s, s, c
    return R


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(np.shape(a) + (3, 3))
    R[..., 1, 1] = 1
    R[..., 0, 0], R[..., 0, 2], R[..., 2, 0], R[..., 2, 2] = c, s, -s, c
    return R


def synthetic_motion(rng, frames, turn=1.0, still=0):
    """(frames, 21, 3) float32: walking with swinging limbs, a yaw turning `turn` turns (through -Z),
    a drifting pelvis height and bend, small noise; the last `still` frames stand still (foot contacts)."""
    t = np.arange(frames, dtype=np.float64)
    moving = np.minimum(t, frames - 1 - still)
    phase = 2 * np.pi * moving / (FPS * rng.uniform(0.9, 1.3)) + rng.uniform(0, 2 * np.pi)
    local = np.zeros((frames, JOINTS, 3, 3)) + np.eye(3)
    swing = rng.uniform(0.3, 0.5)
    for hip, knee, sign in ((11, 12, 1.0), (16, 17, -1.0)):
        local[:, hip] = _rot_x(sign * swing * np.sin(phase))
        local[:, knee] = _rot_x(0.4 * (1 + np.sin(phase + sign)))
    for sh, el, sign in ((5, 6, -1.0), (8, 9, 1.0)):
        local[:, sh] = _rot_x(sign * 0.4 * np.sin(phase)) @ _rot_y(np.full(frames, 0.1 * sign))
        local[:, el] = _rot_x(np.full(frames, -0.3) - 0.2 * np.sin(phase))
    local[:, 1] = _rot_x(0.15 * np.sin(moving / 9.0))
    yaw = 2 * np.pi * turn * moving / max(frames - 1, 1) + rng.uniform(0, 2 * np.pi)
    glob = [None] * JOINTS
    pos = np.zeros((frames, JOINTS, 3))
    root_rot = _rot_y(yaw)
    speed = rng.uniform(8.0, 14.0)  # units per frame
    step = np.stack([np.sin(yaw), np.zeros(frames), np.cos(yaw)], -1) * speed
    step[frames - 1 - still:] = 0
    pos[:, 0] = np.cumsum(step, 0) + [rng.uniform(-500, 500), 0, rng.uniform(-500, 500)]
    pos[:, 0, 1] = REST[0, 1] + 15 * np.sin(2 * moving / 5.0)
    glob[0] = root_rot
    for j in range(1, JOINTS):
        p = PARENTS[j]
        parent_rot = glob[p] if p > 0 else root_rot
        glob[j] = parent_rot @ local[:, j]
        pos[:, j] = pos[:, p] + np.einsum("tij,j->ti", glob[p] if p > 0 else root_rot, REST[j] - REST[p])
    pos += rng.normal(0, 0.5, pos.shape) * (t < frames - still)[:, None, None]
    return pos.astype(np.float32)


def synthetic_set(seed, count, min_frames=24, max_frames=196):
    """count motions (lengths in [min_frames, max_frames]) -> joints (count, T, 21, 3), lengths (count,)."""
    rng = np.random.default_rng(seed)
    lengths = rng.integers(min_frames, max_frames + 1, count)
    T = int(lengths.max())
    joints = np.zeros((count, T, JOINTS, 3), np.float32)
    for i, L in enumerate(lengths):
        m = synthetic_motion(rng, int(L), turn=rng.uniform(-1.3, 1.3), still=int(rng.integers(0, L // 3)))
        joints[i, :L] = m
        joints[i, L:] = m[-1]
    return joints, lengths.astype(np.int64)
