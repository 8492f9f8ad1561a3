"""Independent numpy reference of the weight-free motion features (metrics/motion_features.cpp).

Written from the definitions in the comment block of motion_features.cpp, vectorised over frames;
all arithmetic in float64, the result rounded to float32 at the end.
"""
import numpy as np

KINETIC_DIM = 66
GEOMETRIC_DIM = 54


def _as64(joints):
    j = np.asarray(joints, dtype=np.float32).astype(np.float64)
    if j.ndim != 3 or j.shape[1:] not in ((22, 3), (21, 3)) or j.shape[0] < 3:
        raise ValueError("joints must be (L>=3, 22, 3) or KIT-ML's (L>=3, 21, 3)")
    return j


def kinetic_features(joints, fps=20.0):
    j = _as64(joints)
    fps = float(np.float32(fps))
    v = (j[1:] - j[:-1]) * fps                      # (L-1, 22, 3)
    a = (j[2:] - 2.0 * j[1:-1] + j[:-2]) * fps * fps  # (L-2, 22, 3)
    h = np.mean(0.5 * (v[..., 0] ** 2 + v[..., 2] ** 2), axis=0)
    vert = np.mean(0.5 * v[..., 1] ** 2, axis=0)
    e = np.mean(np.linalg.norm(a, axis=-1), axis=0)
    return np.stack([h, vert, e], axis=1).reshape(-1).astype(np.float32)


def _angle(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def geometric_features(joints, fps=20.0):
    j = _as64(joints)
    floor = j[..., 1].min()  # over every joint of the skeleton
    if j.shape[1] == 21:  # KIT-ML: its named joints moved to the SMPL indices the relations use
        from reference import kit_ml
        j = kit_ml.as_smpl_slots(j)
    fps = float(np.float32(fps))
    L = j.shape[0]
    y = j[..., 1]

    across = (j[:, 2] - j[:, 1]) + (j[:, 17] - j[:, 16])
    fwd = np.stack([across[:, 2], np.zeros(L), -across[:, 0]], axis=1)
    n = np.linalg.norm(fwd, axis=1)
    small = n < 1e-8
    fwd = np.where(small[:, None], np.array([0.0, 0.0, 1.0]), fwd / np.where(small, 1.0, n)[:, None])
    left = np.stack([fwd[:, 2], np.zeros(L), -fwd[:, 0]], axis=1)
    yaw = np.arctan2(fwd[:, 0], fwd[:, 2])

    up = np.broadcast_to([0.0, 1.0, 0.0], (L, 3))
    down = -up
    rel = j - j[:, :1]

    def d(x, u):
        return np.sum(x * u, axis=-1)

    per_frame = [
        y[:, 0] - floor,
        y[:, 15] - floor,
        y[:, 20] - y[:, 15],
        y[:, 21] - y[:, 15],
        y[:, 20] - y[:, 0],
        y[:, 21] - y[:, 0],
        y[:, 10] - floor,
        y[:, 11] - floor,
        np.linalg.norm(j[:, 20] - j[:, 21], axis=1),
        np.linalg.norm(j[:, 10] - j[:, 11], axis=1),
        _angle(j[:, 1] - j[:, 4], j[:, 7] - j[:, 4]),
        _angle(j[:, 2] - j[:, 5], j[:, 8] - j[:, 5]),
        _angle(j[:, 16] - j[:, 18], j[:, 20] - j[:, 18]),
        _angle(j[:, 17] - j[:, 19], j[:, 21] - j[:, 19]),
        _angle(j[:, 12] - j[:, 0], up),
        _angle(j[:, 4] - j[:, 1], down),
        _angle(j[:, 5] - j[:, 2], down),
        d(rel[:, 20], fwd),
        d(rel[:, 21], fwd),
        d(rel[:, 20], left),
        -d(rel[:, 21], left),
        d(rel[:, 10], fwd),
        d(rel[:, 11], fwd),
    ]
    v = (j[1:, 0] - j[:-1, 0]) * fps
    dyaw = yaw[1:] - yaw[:-1]
    dyaw = dyaw - 2.0 * np.pi * np.floor((dyaw + np.pi) / (2.0 * np.pi))
    per_frame += [
        np.sqrt(v[:, 0] ** 2 + v[:, 2] ** 2),
        d(v, fwd[:-1]),
        d(v, left[:-1]),
        dyaw * fps,
    ]
    out = []
    for q in per_frame:
        out += [q.mean(), q.std()]
    return np.asarray(out, dtype=np.float64).astype(np.float32)


def motion_features(joints, fps=20.0, kind="kinetic"):
    if kind == "kinetic":
        return kinetic_features(joints, fps)
    if kind == "geometric":
        return geometric_features(joints, fps)
    raise ValueError(kind)
