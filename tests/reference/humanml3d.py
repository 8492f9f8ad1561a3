"""Independent numpy reference of the HumanML3D motion representation (evaluator/features/humanml3d.cpp).

Written from the definitions (docs/protocol.md 1.8 and Guo et al. 2022's published feature extraction),
vectorised over frames, all arithmetic in float64 and the result rounded to float32 at the end.
Quaternions are (w, x, y, z); q rotates v as q v q^-1.

features_from_joints(joints) mirrors the C++ steps one by one:
  [optional] uniform skeleton -> floor (min y over all frames and joints = 0) -> root x,z of frame 0
  to the origin -> rotate about +y so the frame-0 facing (hips and shoulders across-vector, crossed
  with up) is +Z -> foot contacts -> inverse kinematics on the chains (root rotation from the
  Gaussian-smoothed facing, frame 0 forced to identity) -> 6D of joints 1..J-1 -> root half yaw
  increment, root velocity in the facing frame, root height, ric, local velocities.
"""
from collections import namedtuple

import numpy as np

T2M_RAW_OFFSETS = np.array(
    [[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, -1, 0],
     [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, 0, 1],
     [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0]], dtype=np.float64)
T2M_CHAINS = [[0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21],
              [9, 13, 16, 18, 20]]
R_HIP, L_HIP, R_SHOULDER, L_SHOULDER = 2, 1, 17, 16
LEFT_FOOT, RIGHT_FOOT = [7, 10], [8, 11]
LEG = [5, 8]  # bones whose lengths set the uniform-skeleton scale

# A skeleton of the representation; every function below takes one (default T2M). KIT-ML's is in
# tests/reference/kit_ml.py.
Skeleton = namedtuple("Skeleton", "raw_offsets chains r_hip l_hip r_shoulder l_shoulder left_foot right_foot leg "
                                  "feet_threshold")
T2M = Skeleton(T2M_RAW_OFFSETS, T2M_CHAINS, R_HIP, L_HIP, R_SHOULDER, L_SHOULDER, LEFT_FOOT, RIGHT_FOOT, LEG, 0.002)


def feature_dim(joints):
    return 4 + (joints - 1) * 9 + joints * 3 + 4


def joints_from_dim(dim):
    # dim = 12 J - 1
    if (dim + 1) % 12 != 0:
        raise ValueError(f"{dim} is not 12 J - 1")
    return (dim + 1) // 12


# ---------------------------------------------------------------- quaternions
def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def qinv(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qrot(q, v):
    q, v = np.broadcast_arrays(q, np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], -1))
    return qmul(qmul(q, v), qinv(q))[..., 1:]


def qbetween(u, v):
    """Shortest rotation taking direction u to direction v (normalised (|u||v| + u.v, u x v))."""
    u, v = np.broadcast_arrays(u, v)
    w = np.sqrt((u * u).sum(-1) * (v * v).sum(-1)) + (u * v).sum(-1)
    q = np.concatenate([w[..., None], np.cross(u, v)], -1)
    n = np.linalg.norm(q, axis=-1)
    bad = n < 1e-12 * np.maximum(1.0, (u * u).sum(-1))
    if np.any(bad):  # opposite directions: half turn about an axis perpendicular to u
        ub = u[bad]
        axis = np.cross(ub, np.where(np.abs(ub[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        q[bad] = np.concatenate([np.zeros((len(ub), 1)), axis], -1)
        n[bad] = 1.0
    return q / n[..., None]


def qmatrix(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)],
                    -2)


def yaw_quat(half_angle):
    return np.stack([np.cos(half_angle), 0 * half_angle, np.sin(half_angle), 0 * half_angle], -1)


# ---------------------------------------------------------------- recovery
def recover_from_ric(features):
    """(..., T, D) features -> (..., T, J, 3) float32 joints (docs/protocol.md 1.8)."""
    f = np.asarray(features, dtype=np.float32).astype(np.float64)
    J = joints_from_dim(f.shape[-1])
    T = f.shape[-2]
    a = np.zeros(f.shape[:-1])
    a[..., 1:] = np.cumsum(f[..., :-1, 0], axis=-1)
    q = yaw_quat(a)                                           # world -> facing
    v = np.zeros(f.shape[:-1] + (3,))
    v[..., 1:, 0] = f[..., :-1, 1]
    v[..., 1:, 2] = f[..., :-1, 2]
    root = np.cumsum(qrot(qinv(q), v), axis=-2)
    root[..., 1] = f[..., 3]
    ric = f[..., 4:4 + (J - 1) * 3].reshape(f.shape[:-1] + (J - 1, 3))
    body = qrot(qinv(q)[..., None, :], ric)
    body[..., 0] += root[..., None, 0]
    body[..., 2] += root[..., None, 2]
    out = np.concatenate([root[..., None, :], body], axis=-2)
    assert out.shape[-3] == T
    return out.astype(np.float32)


# ---------------------------------------------------------------- extraction
def gaussian_smooth(x, sigma=20.0, truncate=4.0):
    """Gaussian filter along axis 0 with edge ('nearest') padding, radius int(truncate*sigma+0.5)."""
    r = int(truncate * sigma + 0.5)
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    T = x.shape[0]
    idx = np.clip(np.arange(T)[:, None] + np.arange(-r, r + 1)[None, :], 0, T - 1)
    return np.einsum("tk,tk...->t...", np.broadcast_to(k, idx.shape), x[idx])


def _forward(p, face="published", sk=T2M):
    shoulders = p[:, sk.r_shoulder] - p[:, sk.l_shoulder]
    if face == "published":   # the feature IK's across: (left - right hip) + (right - left shoulder)
        across = (p[:, sk.l_hip] - p[:, sk.r_hip]) + shoulders
    else:                     # both right minus left, as the initial facing step
        across = (p[:, sk.r_hip] - p[:, sk.l_hip]) + shoulders
    across = across / np.linalg.norm(across, axis=-1, keepdims=True)
    return np.cross(np.array([0.0, 1.0, 0.0]), across)


def inverse_kinematics(p, smooth=True, sigma=20.0, face="published", sk=T2M):
    """(T, J, 3) -> (T, J, 4) quaternions: [:, 0] root (world -> facing, frame 0 = identity), [:, j]
    the local rotation of the bone ending at j (chains each start from the root rotation)."""
    T, J, _ = p.shape
    fwd = _forward(p, face, sk)
    if smooth:
        fwd = gaussian_smooth(fwd, sigma)
    fwd /= np.linalg.norm(fwd, axis=-1, keepdims=True)
    root = qbetween(fwd, np.array([0.0, 0.0, 1.0]))
    root[0] = [1.0, 0.0, 0.0, 0.0]
    quat = np.zeros((T, J, 4))
    quat[:, :, 0] = 1.0
    quat[:, 0] = root
    for chain in sk.chains:
        R = root
        for a, b in zip(chain[:-1], chain[1:]):
            bone = p[:, b] - p[:, a]
            bone = bone / np.linalg.norm(bone, axis=-1, keepdims=True)
            g = qbetween(np.asarray(sk.raw_offsets[b], np.float64), bone)
            loc = qmul(qinv(R), g)
            quat[:, b] = loc
            R = qmul(R, loc)
    return quat


def forward_kinematics(quat, root_pos, offsets, sk=T2M):
    T, J, _ = quat.shape
    out = np.zeros((T, J, 3))
    out[:, 0] = root_pos
    for chain in sk.chains:
        R = quat[:, 0]
        for a, b in zip(chain[:-1], chain[1:]):
            R = qmul(R, quat[:, b])
            out[:, b] = out[:, a] + qrot(R, np.broadcast_to(offsets[b], (T, 3)))
    return out


def skeleton_offsets(frame, sk=T2M):
    """HumanML3D's offsets of one (J, 3) frame: raw direction x bone length."""
    raw = np.asarray(sk.raw_offsets, np.float64)
    off = raw.copy()
    for chain in sk.chains:
        for a, b in zip(chain[:-1], chain[1:]):
            off[b] = raw[b] * np.linalg.norm(frame[b] - frame[a])
    return off


def uniform_skeleton(p, target_offsets, sk=T2M):
    src = skeleton_offsets(p[0], sk)
    tgt = np.asarray(target_offsets, np.float64)
    leg = sk.leg
    scale = (np.abs(tgt[leg[0]]).max() + np.abs(tgt[leg[1]]).max()) / \
            (np.abs(src[leg[0]]).max() + np.abs(src[leg[1]]).max())
    quat = inverse_kinematics(p, smooth=False, sk=sk)
    return forward_kinematics(quat, p[:, 0] * scale, tgt, sk)


def normalise(joints, uniform=False, target_offsets=None, sk=T2M):
    """Steps 1-4: [uniform skeleton], floor, origin, initial facing +Z. Returns float64 (T, J, 3)."""
    p = np.asarray(joints, dtype=np.float32).astype(np.float64)
    if uniform:
        p = uniform_skeleton(p, target_offsets, sk)
    p = p.copy()
    p[..., 1] -= p[..., 1].min()
    p = p - p[0, 0] * np.array([1.0, 0.0, 1.0])
    f0 = _forward(p[:1], face="initial", sk=sk)[0]
    f0 /= np.linalg.norm(f0)
    return qrot(qbetween(f0, np.array([0.0, 0.0, 1.0])), p)


def features_from_joints(joints, feet_threshold=None, smooth_forward=True, sigma=20.0,
                         uniform=False, target_offsets=None, face="published", root_sign_fix=True, sk=T2M):
    """(T, J, 3) joints -> (T-1, 12 J - 1) float32 features (T2M: 22 -> 263; KIT: 21 -> 251).
    feet_threshold None: the skeleton's (0.002 T2M, 0.05 KIT)."""
    if feet_threshold is None:
        feet_threshold = sk.feet_threshold
    p = normalise(joints, uniform, target_offsets, sk)
    T, J, _ = p.shape
    d = p[1:] - p[:-1]
    sq = (d * d).sum(-1)
    contacts = (sq[:, list(sk.left_foot) + list(sk.right_foot)] < feet_threshold).astype(np.float64)

    quat = inverse_kinematics(p, smooth=smooth_forward, sigma=sigma, face=face, sk=sk)
    r = quat[:, 0]
    m = qmatrix(quat[:, 1:])                                  # (T, J-1, 3, 3)
    rot6d = np.concatenate([m[..., :, 0], m[..., :, 1]], -1).reshape(T, -1)

    dr = qmul(r[1:], qinv(r[:-1]))
    if root_sign_fix:
        dr = np.where(dr[:, :1] < 0, -dr, dr)
    ang = np.arcsin(np.clip(dr[:, 2], -1.0, 1.0))
    lin = qrot(r[1:], p[1:, 0] - p[:-1, 0])

    ric = p.copy()
    ric[..., 0] -= p[:, :1, 0]
    ric[..., 2] -= p[:, :1, 2]
    ric = qrot(r[:, None], ric)
    local_vel = qrot(r[:-1, None], d).reshape(T - 1, -1)

    out = np.concatenate([ang[:, None], lin[:, [0, 2]], p[:-1, 0, 1:2],
                          ric[:-1, 1:].reshape(T - 1, -1), rot6d[:-1], local_vel, contacts], -1)
    return out.astype(np.float32)


# ---------------------------------------------------------------- SMPL forward kinematics
SMPL_PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19]


def rodrigues(aa):
    aa = np.asarray(aa, np.float64)
    th = np.linalg.norm(aa, axis=-1)[..., None, None]
    k = aa / np.maximum(np.linalg.norm(aa, axis=-1, keepdims=True), 1e-300)
    K = np.zeros(aa.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)


def smpl_fk(root_orient, body_pose, root_trans, rest):
    T = len(root_orient)
    R = rodrigues(np.concatenate([root_orient, body_pose], -1).reshape(T, 22, 3))
    rest = np.asarray(rest, np.float64)
    G = [None] * 22
    out = np.zeros((T, 22, 3))
    G[0] = R[:, 0]
    out[:, 0] = rest[0] + np.asarray(root_trans, np.float64)
    for j in range(1, 22):
        p = SMPL_PARENTS[j]
        G[j] = G[p] @ R[:, j]
        out[:, j] = out[:, p] + G[p] @ (rest[j] - rest[p])
    return out.astype(np.float32)
