"""PyTorch twin of the UniHM object encoder (model/object_encoder.hpp): PointNet++ SSG (Qi et al. 2017).

Plain torch ops (no CUDA extension): farthest point sampling and ball query are written with tensor ops
and follow the reference CUDA kernels' rules (FPS starts at point 0, first index wins a tie; ball query
keeps the first nsample points in index order with d^2 < r^2 and pads with the first one found).
Squared distances: float32 coordinate differences, squared and summed in float64 (exact products), the
same arithmetic as model/point_sampling.cpp, so the selected indices agree exactly.

Shared MLPs are 1x1 convolutions written as nn.Linear (no bias) + nn.BatchNorm1d + ReLU; the C++ folds the
eval-mode BatchNorm into the Linear. state_dict names = the C++ tensor names without "object.".
"""
import numpy as np
import torch
from torch import nn

PAPER_CONFIG = {
    "num_points": 1024,
    "sa1": {"npoint": 512, "radius": 0.2, "nsample": 32, "mlp": (64, 64, 128)},
    "sa2": {"npoint": 128, "radius": 0.4, "nsample": 64, "mlp": (128, 128, 256)},
    "sa3": {"mlp": (512, 1024)},
    "dim": 512,
    "bn_eps": 1e-5,
}


def _squared_distances(points, centres):
    """(M, N) float64 squared distances from float32 (N, 3) points to (M, 3) centres."""
    diff = (points[None, :, :] - centres[:, None, :]).double()
    return diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1] + diff[..., 2] * diff[..., 2]


def farthest_point_sampling(points, n):
    """n indices (int64 tensor) of (N, 3) float32 points, starting at 0."""
    points = torch.as_tensor(points, dtype=torch.float32)
    if not 1 <= n <= points.shape[0]:
        raise ValueError(f"cannot choose {n} of {points.shape[0]} points")
    nearest = torch.full((points.shape[0],), float("inf"), dtype=torch.float64)
    chosen = torch.zeros(n, dtype=torch.int64)
    for s in range(1, n):
        d = _squared_distances(points, points[chosen[s - 1]][None])[0]
        nearest = torch.minimum(nearest, d)
        chosen[s] = torch.argmax(nearest)  # the first maximal index
    return chosen


def ball_query(points, centres, radius, nsample):
    """(M, nsample) int64 indices: the first nsample points with d^2 < r^2 (r as float32), padded."""
    points = torch.as_tensor(points, dtype=torch.float32)
    centres = torch.as_tensor(centres, dtype=torch.float32)
    r = float(np.float32(radius))
    inside = _squared_distances(points, centres) < r * r
    n = points.shape[0]
    order = torch.where(inside, torch.arange(n)[None, :], torch.full_like(inside, n, dtype=torch.int64))
    first = torch.sort(order, dim=1).values[:, :nsample]
    if first.shape[1] < nsample:
        first = torch.cat([first, torch.full((first.shape[0], nsample - first.shape[1]), n)], dim=1)
    pad = torch.where(first[:, :1] < n, first[:, :1], torch.zeros_like(first[:, :1]))
    return torch.where(first < n, first, pad.expand_as(first))


class Unit(nn.Module):
    """One 1x1-conv layer: Linear (no bias) -> BatchNorm1d -> ReLU over (rows, channels)."""

    def __init__(self, inp, out, eps):
        super().__init__()
        self.linear = nn.Linear(inp, out, bias=False)
        self.bn = nn.BatchNorm1d(out, eps=eps)

    def forward(self, x):
        return torch.relu(self.bn(self.linear(x)))


class SetAbstraction(nn.Module):
    def __init__(self, inp, widths, eps, npoint=None, radius=None, nsample=None):
        super().__init__()
        self.npoint, self.radius, self.nsample = npoint, radius, nsample
        layers = []
        for w in widths:
            layers.append(Unit(inp, w, eps))
            inp = w
        self.mlp = nn.Sequential(*layers)

    def forward(self, xyz, features):
        """Local level: (new_xyz (npoint, 3), new_features (npoint, C)); global: (None, (C,))."""
        if self.npoint is None:
            x = xyz if features is None else torch.cat([xyz, features], dim=1)
            return None, self.mlp(x).max(dim=0).values
        new_xyz = xyz[farthest_point_sampling(xyz, self.npoint)]
        group = ball_query(xyz, new_xyz, self.radius, self.nsample)  # (npoint, nsample)
        rel = xyz[group] - new_xyz[:, None, :]
        x = rel if features is None else torch.cat([rel, features[group]], dim=2)
        h = self.mlp(x.reshape(-1, x.shape[-1])).reshape(self.npoint, self.nsample, -1)
        return new_xyz, h.max(dim=1).values


class PointNet2Encoder(nn.Module):
    def __init__(self, cfg=None):
        super().__init__()
        cfg = cfg or PAPER_CONFIG
        self.cfg = cfg
        eps = cfg["bn_eps"]
        s1, s2, s3 = cfg["sa1"], cfg["sa2"], cfg["sa3"]
        self.sa1 = SetAbstraction(3, s1["mlp"], eps, s1["npoint"], s1["radius"], s1["nsample"])
        self.sa2 = SetAbstraction(3 + s1["mlp"][-1], s2["mlp"], eps, s2["npoint"], s2["radius"], s2["nsample"])
        self.sa3 = SetAbstraction(3 + s2["mlp"][-1], s3["mlp"], eps)
        self.head = nn.Linear(s3["mlp"][-1], cfg["dim"])

    def config(self, prefix="object."):
        c = self.cfg
        meta = {prefix + "encoder": "pointnet2_ssg", prefix + "num_points": str(c["num_points"]),
                prefix + "dim": str(c["dim"]), prefix + "bn_eps": repr(float(c["bn_eps"]))}
        for level in ("sa1", "sa2", "sa3"):
            meta[f"{prefix}{level}.mlp"] = ",".join(str(w) for w in c[level]["mlp"])
            if level != "sa3":
                meta[f"{prefix}{level}.npoint"] = str(c[level]["npoint"])
                meta[f"{prefix}{level}.radius"] = repr(float(c[level]["radius"]))
                meta[f"{prefix}{level}.nsample"] = str(c[level]["nsample"])
        return meta

    def export_tensors(self, prefix="object."):
        """({prefix + state-dict name: numpy}, metadata); num_batches_tracked stays int64."""
        tensors = {}
        for k, v in self.state_dict().items():
            v = v.detach().cpu()
            tensors[prefix + k] = v.numpy().copy() if not v.is_floating_point() else v.float().numpy().copy()
        return tensors, self.config(prefix)

    def forward(self, points):
        xyz = torch.as_tensor(points, dtype=torch.float32)
        xyz1, f1 = self.sa1(xyz, None)
        xyz2, f2 = self.sa2(xyz1, f1)
        _, g = self.sa3(xyz2, f2)
        return self.head(g)

    @torch.no_grad()
    def encode(self, points):
        """The object latent (dim,) as float32 numpy; the module must be in eval() mode."""
        return self(points).numpy()
