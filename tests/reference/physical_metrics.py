"""Independent numpy references for the physical metrics (docs/protocol.md 3 and 4), written from the
published definitions (CHOIS / OMOMO evaluation code, HuMoR's floor estimate), not from the C++.

Geometry here is brute force: point-triangle distances over every triangle (Ericson's closest-point
regions) and the inside test by the generalised winding number (sum of signed solid angles,
Van Oosterom & Strackee), so it shares no algorithm with the Embree-based C++ signed distance.
"""
import numpy as np


# ---------------------------------------------------------------- geometry

def point_triangle_distance(points, tri):
    """Distance from each point (P, 3) to one triangle tri (3, 3), float64."""
    a, b, c = tri.astype(np.float64)
    p = points.astype(np.float64)
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = ap @ ab, ap @ ac
    bp = p - b
    d3, d4 = bp @ ab, bp @ ac
    cp = p - c
    d5, d6 = cp @ ab, cp @ ac
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    with np.errstate(divide="ignore", invalid="ignore"):
        v_in = vb / denom
        w_in = vc / denom
    closest = a + v_in[:, None] * ab + w_in[:, None] * ac  # interior by default
    # vertex and edge regions, checked in an order where later rules win
    rules = []
    with np.errstate(divide="ignore", invalid="ignore"):
        # edge BC
        m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        rules.append((m, b + w[:, None] * (c - b)))
        # edge AC
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        w = d2 / (d2 - d6)
        rules.append((m, a + w[:, None] * ac))
        rules.append(((d6 >= 0) & (d5 <= d6), np.broadcast_to(c, p.shape)))
        # edge AB
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        v = d1 / (d1 - d3)
        rules.append((m, a + v[:, None] * ab))
    rules.append(((d3 >= 0) & (d4 <= d3), np.broadcast_to(b, p.shape)))
    rules.append(((d1 <= 0) & (d2 <= 0), np.broadcast_to(a, p.shape)))
    for mask, q in rules:  # Ericson's priority A > B > AB > C > AC > BC > interior: later rules win
        closest = np.where(mask[:, None], q, closest)
    return np.linalg.norm(p - closest, axis=1)


def mesh_distance(points, vertices, faces):
    """Unsigned distance of points (P, 3) to the mesh surface, brute force over faces."""
    best = np.full(len(points), np.inf)
    for f in faces:
        best = np.minimum(best, point_triangle_distance(points, vertices[f]))
    return best


def winding_number(points, vertices, faces):
    """Generalised winding number: 1 inside a closed outward mesh, 0 outside."""
    p = points.astype(np.float64)
    total = np.zeros(len(p))
    v = vertices.astype(np.float64)
    for f in faces:
        a, b, c = v[f[0]] - p, v[f[1]] - p, v[f[2]] - p
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la
               + np.einsum("ij,ij->i", c, a) * lb)
        total += 2 * np.arctan2(det, den)
    return total / (4 * np.pi)


def signed_distance(points, vertices, faces):
    """Negative inside (winding number > 0.5)."""
    d = mesh_distance(points, vertices, faces)
    return np.where(winding_number(points, vertices, faces) > 0.5, -d, d)


# ---------------------------------------------------------------- contact

def contact_chois(hand_points, object_vertices, threshold=0.05):
    """hand_points (T, H, 3), vertices (V, 3): per-frame flag, min over hands of the nearest-vertex
    distance < threshold (CHOIS compute_metrics)."""
    d = np.linalg.norm(hand_points[:, :, None, :].astype(np.float64) - object_vertices[None, None].astype(np.float64),
                       axis=-1)
    return (d.min(axis=2) < threshold).any(axis=1)


def contact_ratio_surface(points, vertices, faces, threshold=0.05):
    """points (T, P, 3): frames with any point within threshold (<=) of the surface."""
    t, p, _ = points.shape
    d = mesh_distance(points.reshape(-1, 3), vertices, faces).reshape(t, p)
    return (d <= threshold).any(axis=1)


def contact_agreement(pred, truth):
    """CHOIS precision / recall / F1 from the TP/FP/FN counting loop."""
    pred, truth = np.asarray(pred, bool), np.asarray(truth, bool)
    tp = int(np.sum(pred & truth))
    fp = int(np.sum(pred & ~truth))
    fn = int(np.sum(~pred & truth))
    precision = tp / (tp + fp) if tp + fp else 0.0
    recall = tp / (tp + fn) if tp + fn else 0.0
    f1 = 0.0 if precision == 0 and recall == 0 else 2 * precision * recall / (precision + recall)
    return precision, recall, f1


# ---------------------------------------------------------------- penetration and collision

def penetration(signed):
    return float(np.mean(np.maximum(0.0, -np.asarray(signed, np.float64))))


def collision_omomo(signed, depth=0.04):
    """OMOMO/CHOIS compute_collision: per frame the mean |d| of points with d < 0 and |d| > depth;
    averaged over frames that have such points; plus the fraction of those frames."""
    total, count = 0.0, 0
    for row in np.asarray(signed, np.float64):
        neg = np.abs(row[row < 0])
        deep = neg[neg > depth]
        if len(deep):
            total += deep.mean()
            count += 1
    return (total / count if count else 0.0), count / len(signed)


def collision_object(signed, tolerance=0.01):
    s = np.asarray(signed, np.float64)
    hit = s < -tolerance
    depth = float(-s[hit].mean()) if hit.any() else 0.0
    return float(hit.any(axis=1).mean()), depth


def collision_scene(occupancy, min_corner, voxel, points, rounding="floor", out_of_bounds="free"):
    """points (T, P, 3); occupancy (nx, ny, nz) bool."""
    u = (points.astype(np.float64) - np.asarray(min_corner, np.float64)) / voxel
    idx = np.floor(u) if rounding == "floor" else np.trunc(u)
    dims = np.array(occupancy.shape)
    inside = np.all((idx >= 0) & (idx < dims), axis=-1)
    safe = np.where(inside[..., None], idx, 0).astype(np.int64)
    occ = occupancy[safe[..., 0], safe[..., 1], safe[..., 2]].astype(bool)
    occ = np.where(inside, occ, out_of_bounds == "occupied")
    return float(occ.mean(axis=1).mean()), float(occ.any(axis=1).mean())


# ---------------------------------------------------------------- foot sliding

def dbscan_labels(x, eps, min_samples):
    """sklearn.cluster.DBSCAN labels for 1-D data (brute-force neighbourhoods, expansion in index
    order, border points to the first cluster that reaches them, noise -1)."""
    x = np.asarray(x, np.float64)
    n = len(x)
    neighbours = [np.nonzero(np.abs(x - x[i]) <= eps)[0] for i in range(n)]
    core = np.array([len(nb) >= min_samples for nb in neighbours])
    labels = np.full(n, -1)
    label = 0
    for i in range(n):
        if labels[i] != -1 or not core[i]:
            continue
        stack = [i]
        while stack:
            j = stack.pop()
            if labels[j] != -1:
                continue
            labels[j] = label
            if core[j]:
                stack.extend(k for k in neighbours[j] if labels[k] == -1)
        label += 1
    return labels


def floor_height(joints, up=1, vel_thresh=0.005, eps=0.005, min_samples=3):
    """HuMoR / CHOIS determine_floor_height_and_contacts: static toe heights clustered, the
    smallest cluster median (noise counts as a cluster, as np.unique(labels) includes -1)."""
    heights, static = [], []
    for toe in (10, 11):
        seq = joints[:, toe, :].astype(np.float64)
        vel = np.linalg.norm(seq[1:] - seq[:-1], axis=1)
        vel = np.append(vel, vel[-1])
        heights.append(seq[vel < vel_thresh, up])
    allh = np.concatenate(heights)
    if len(allh) == 0:
        return 0.0
    labels = dbscan_labels(allh, eps, min_samples)
    return min(np.median(allh[labels == k]) for k in np.unique(labels))


def foot_sliding(joints, up=1, floor=None):
    """CHOIS compute_foot_sliding_for_smpl, y-up: horizontal axes are the other two."""
    j = joints.astype(np.float64).copy()
    if floor is None:
        floor = floor_height(joints, up)
    j[:, :, up] -= floor
    horiz = [a for a in range(3) if a != up]
    t = len(j)
    total = 0.0
    for joint, h in ((7, 0.08), (10, 0.04), (8, 0.08), (11, 0.04)):
        pos = j[:, joint]
        disp = np.linalg.norm(pos[1:][:, horiz] - pos[:-1][:, horiz], axis=1)
        height = pos[:-1, up]
        stats = np.abs(disp * (2 - 2 ** (height / h)))[height < h]
        total += np.sum(stats) / t * 1000
    return total / 4


# ---------------------------------------------------------------- proxy hand point

def proxy_hand_points(joints, offset=0.09):
    """(T, 2, 3): wrist + offset * unit(wrist - elbow), left (18 -> 20) then right (19 -> 21)."""
    out = []
    for elbow, wrist in ((18, 20), (19, 21)):
        d = joints[:, wrist].astype(np.float64) - joints[:, elbow]
        out.append(joints[:, wrist] + offset * d / np.linalg.norm(d, axis=1, keepdims=True))
    return np.stack(out, axis=1)


# ---------------------------------------------------------------- CHOIS sampled SDF grid

def chois_grid_signed_distance(points, vertices, faces, resolution):
    """CHOIS compute_collision's lookup: nodes at -1 + 2k/(res-1) of ((p - bbox centre) * 2 / max
    extent), F.grid_sample(align_corners=True, padding_mode='border') = trilinear with clamping."""
    lo, hi = vertices.min(axis=0).astype(np.float64), vertices.max(axis=0).astype(np.float64)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    axis = -1 + 2 * np.arange(resolution) / (resolution - 1)
    nodes = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3) * half + centre
    grid = signed_distance(nodes, vertices, faces).reshape(resolution, resolution, resolution)
    g = np.clip(((points - centre) / half + 1) / 2 * (resolution - 1), 0, resolution - 1)
    i0 = np.minimum(np.floor(g).astype(int), resolution - 2)
    w = g - i0
    out = np.zeros(len(points))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                weight = ((w[:, 0] if dx else 1 - w[:, 0]) * (w[:, 1] if dy else 1 - w[:, 1])
                          * (w[:, 2] if dz else 1 - w[:, 2]))
                out += weight * grid[i0[:, 0] + dx, i0[:, 1] + dy, i0[:, 2] + dz]
    return out
