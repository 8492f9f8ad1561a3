"""CHOIS signed-distance grid, written from its definition (docs/protocol.md 3), for parity tests.

A grid holds n^3 signed distances in unit-cube units at the nodes u_k = -1 + 2k/(n-1) on each axis,
array order [ix][iy][iz], where a world point p maps to u = (p - bbox_centre) * 2 / max_extent. CHOIS
reads it with torch.nn.functional.grid_sample(align_corners=True, padding_mode="border") after
flipping the query to (z, y, x): trilinear interpolation with the coordinates clamped to the cube,
times max_extent / 2 for metres.

Two readers are given: `lookup` (scipy's RegularGridInterpolator on clamped coordinates) and
`lookup_grid_sample` (the torch call as CHOIS makes it), so the C++ reader meets two independent ones.
"""
import numpy as np
from scipy.interpolate import RegularGridInterpolator


def grid_axis(n):
    """Node coordinates of one axis in the unit cube (float64)."""
    return -1.0 + 2.0 * np.arange(n) / (n - 1)


def to_unit(points, centre, max_extent):
    return (np.asarray(points, np.float64) - np.asarray(centre, np.float64)) * 2.0 / float(max_extent)


def node_points(n, centre, max_extent):
    """World positions of all nodes, shape (n, n, n, 3), [ix][iy][iz]."""
    a = grid_axis(n)
    u = np.stack(np.meshgrid(a, a, a, indexing="ij"), axis=-1)
    return np.asarray(centre, np.float64) + u * (float(max_extent) / 2.0)


def sample(sdf_metres, n, centre, max_extent):
    """Grid values (unit-cube units) of a world signed-distance function sdf_metres((..., 3)) -> (...)."""
    return sdf_metres(node_points(n, centre, max_extent)) / (float(max_extent) / 2.0)


def lookup(values, centre, max_extent, points):
    """Trilinear, border-clamped lookup in metres at points (P, 3)."""
    n = values.shape[0]
    a = grid_axis(n)
    interp = RegularGridInterpolator((a, a, a), np.asarray(values, np.float64), method="linear")
    u = np.clip(to_unit(points, centre, max_extent), -1.0, 1.0)
    return interp(u) * (float(max_extent) / 2.0)


def lookup_grid_sample(values, centre, max_extent, points):
    """The CHOIS reader: grid_sample on a (1, 1, n, n, n) volume, query flipped to (z, y, x)."""
    import torch
    import torch.nn.functional as F

    vol = torch.from_numpy(np.asarray(values, np.float64))[None, None]
    u = torch.from_numpy(to_unit(points, centre, max_extent))
    grid = u[:, [2, 1, 0]].view(1, -1, 1, 1, 3)
    out = F.grid_sample(vol, grid, mode="bilinear", padding_mode="border", align_corners=True)
    return out.view(-1).numpy() * (float(max_extent) / 2.0)
