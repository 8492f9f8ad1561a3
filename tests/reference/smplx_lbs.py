"""SMPL / SMPL-X linear blend skinning in numpy, from the published formulation (Loper et al. 2015,
Pavlakos et al. 2019): T(beta, theta) = T_bar + B_S(beta) + B_P(theta), with the pose blend shape fed by
the flattened (R_k - I) of every non-root joint; joints J = J_regressor T_shaped; the kinematic chain
G_k = G_parent(k) [R_k | J_k - J_parent(k)]; skinning with G_k [I | -J_k]; translation added last.
"""
import numpy as np


def rodrigues(r):
    """Axis-angle (..., 3) -> rotation matrices (..., 3, 3)."""
    r = np.asarray(r, np.float64)
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    safe = np.where(theta < 1e-12, 1.0, theta)
    k = r / safe
    kx, ky, kz = k[..., 0], k[..., 1], k[..., 2]
    zero = np.zeros_like(kx)
    kmat = np.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], axis=-1).reshape(r.shape[:-1] + (3, 3))
    s = np.sin(theta)[..., None]
    c = np.cos(theta)[..., None]
    eye = np.eye(3)
    return eye + s * kmat + (1 - c) * (kmat @ kmat)


def lbs(model, root_trans, root_orient, body_pose, betas=None):
    """model: dict with v_template (V,3), shapedirs (V,3,B), posedirs (V,3,P), J_regressor (J,V),
    weights (V,J), parents (J,). Returns vertices (T,V,3), joints (T,J,3), float64."""
    vt = np.asarray(model["v_template"], np.float64)
    sd = np.asarray(model["shapedirs"], np.float64)
    pd = np.asarray(model["posedirs"], np.float64)
    jr = np.asarray(model["J_regressor"], np.float64)
    w = np.asarray(model["weights"], np.float64)
    parents = np.asarray(model["parents"])
    n_joints = jr.shape[0]
    shaped = vt.copy()
    if betas is not None and len(betas):
        shaped = shaped + np.einsum("vcb,b->vc", sd[:, :, :len(betas)], np.asarray(betas, np.float64))
    rest_joints = jr @ shaped
    frames = len(root_trans)
    verts_out = np.zeros((frames, len(vt), 3))
    joints_out = np.zeros((frames, n_joints, 3))
    for t in range(frames):
        pose = np.zeros((n_joints, 3))
        pose[0] = root_orient[t]
        pose[1:22] = np.asarray(body_pose[t], np.float64).reshape(21, 3)
        rots = rodrigues(pose)
        feat = (rots[1:] - np.eye(3)).reshape(-1)
        posed = shaped + np.einsum("vcp,p->vc", pd, feat)
        g = np.zeros((n_joints, 4, 4))
        for k in range(n_joints):
            local = np.eye(4)
            local[:3, :3] = rots[k]
            local[:3, 3] = rest_joints[k] - (rest_joints[parents[k]] if k > 0 else 0)
            g[k] = local if k == 0 else g[parents[k]] @ local
        skin = g.copy()
        skin[:, :3, 3] -= np.einsum("kij,kj->ki", g[:, :3, :3], rest_joints)
        blend = np.einsum("vk,kij->vij", w, skin)
        homo = np.concatenate([posed, np.ones((len(posed), 1))], axis=1)
        verts_out[t] = np.einsum("vij,vj->vi", blend, homo)[:, :3] + root_trans[t]
        joints_out[t] = g[:, :3, 3] + root_trans[t]
    return verts_out, joints_out


# SMPL-X kinematic tree (55 joints): body 0..21, jaw 22, eyes 23/24, left hand 25..39, right 40..54.
SMPLX_PARENTS = np.array(
    [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15]
    + [20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38]
    + [21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53])


def random_model(n_vertices=500, n_betas=10, seed=0, parents=SMPLX_PARENTS):
    """A random but well-formed body model: rest joints along a plausible skeleton, vertices scattered
    around them, skinning weights concentrated on the nearest joints (rows sum to 1)."""
    g = np.random.default_rng(seed)
    n_joints = len(parents)
    joints = np.zeros((n_joints, 3))
    for k in range(1, n_joints):
        joints[k] = joints[parents[k]] + g.normal(0, 0.12, 3)
    owner = g.integers(0, n_joints, n_vertices)
    vt = joints[owner] + g.normal(0, 0.05, (n_vertices, 3))
    d = np.linalg.norm(vt[:, None] - joints[None], axis=-1)
    w = np.exp(-d / 0.05)
    w[w < 1e-3 * w.max(axis=1, keepdims=True)] = 0
    w /= w.sum(axis=1, keepdims=True)
    # the regressor: each joint a convex combination of nearby vertices (rows sum to 1)
    jr = np.exp(-np.linalg.norm(joints[:, None] - vt[None], axis=-1) / 0.05)
    jr /= jr.sum(axis=1, keepdims=True)
    return {
        "v_template": vt.astype(np.float32),
        "shapedirs": (g.normal(0, 0.01, (n_vertices, 3, n_betas))).astype(np.float32),
        "posedirs": (g.normal(0, 0.005, (n_vertices, 3, 9 * (n_joints - 1)))).astype(np.float32),
        "J_regressor": jr.astype(np.float32),
        "weights": w.astype(np.float32),
        "parents": parents.copy(),
        "f": g.integers(0, n_vertices, (200, 3)).astype(np.int64),
    }
