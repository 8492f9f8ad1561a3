"""PyTorch twin of the UniHM scene encoder (model/scene_encoder.hpp): a ViT-VAE encoder over a voxel grid.

Plain torch ops: the grid is padded with F.pad, max-pooled with F.max_pool3d, cut into cubes with
reshape / permute, embedded by nn.Linear, run through pre-LN blocks built on nn.MultiheadAttention
(batch_first) and read at the cls token. state_dict names = the C++ tensor names without "scene.".

Design (docs/protocol.md 6 gives only "6 layers, 16 heads, width 1024, FFN 4096; latent 2 x 1024"):
  pad (high end, to a multiple of pool * patch, value pad_value: 1 = outside counts as occupied)
  -> max-pool by `pool` -> patch^3 cubes, tokens in (x, y, z) C order, each cube flattened (dx, dy, dz)
  -> patch_embed + fixed 3-D sin-cos position embedding (centred patch coordinates) -> [cls; tokens]
  -> blocks (x += attn(ln_1 x); x += fc2(GELU(fc1(ln_2 x)))) -> ln_final(cls) -> head -> [mean, logvar].
Paper size: pool 5, patch 10 (1 m cubes of 10 cm cells): 96 tokens on TRUMANS (300,100,400), 192 on
LINGO (400,100,600).
"""
import math

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

PAPER_CONFIG = {"layers": 6, "heads": 16, "width": 1024, "ffn": 4096, "latent": 1024,
                "pool": 5, "patch": 10, "pad_value": 1, "ln_eps": 1e-5}
_INT_KEYS = ("layers", "heads", "width", "ffn", "latent", "pool", "patch", "pad_value")


def sincos3d_position_embedding(counts, width):
    """(tx*ty*tz, width) float32: per axis d = 2 floor(width/6) columns [sin(p w), cos(p w)],
    p = i + 0.5 - n/2 (patch centre from the grid centre), w_k = 10000^(-k/(d/2)); x, y, z, then zeros."""
    d = 2 * (width // 6)
    half = d // 2
    omega = 10000.0 ** (-torch.arange(half, dtype=torch.float64) / half)
    axes = [torch.arange(n, dtype=torch.float64) + 0.5 - n / 2.0 for n in counts]
    gx, gy, gz = torch.meshgrid(*axes, indexing="ij")
    parts = []
    for g in (gx, gy, gz):
        angle = g.reshape(-1, 1) * omega[None, :]
        parts += [torch.sin(angle), torch.cos(angle)]
    pe = torch.cat(parts, dim=1)
    pe = F.pad(pe, (0, width - 3 * d))
    return pe.float()


def voxel_patches(grid, pool, patch, pad_value):
    """(tokens, patch^3) float32 pooled cubes of a (nx, ny, nz) occupancy grid; also the token counts."""
    g = torch.as_tensor(np.asarray(grid) != 0, dtype=torch.float32)
    cell = pool * patch
    counts = [math.ceil(n / cell) for n in g.shape]
    pads = [c * cell - n for c, n in zip(counts, g.shape)]
    g = F.pad(g, (0, pads[2], 0, pads[1], 0, pads[0]), value=float(pad_value))
    pooled = F.max_pool3d(g[None, None], kernel_size=pool, stride=pool)[0, 0]
    tx, ty, tz = counts
    cubes = pooled.reshape(tx, patch, ty, patch, tz, patch).permute(0, 2, 4, 1, 3, 5)
    return cubes.reshape(tx * ty * tz, patch ** 3), counts


class Mlp(nn.Module):
    def __init__(self, width, ffn):
        super().__init__()
        self.fc1 = nn.Linear(width, ffn)
        self.fc2 = nn.Linear(ffn, width)

    def forward(self, x):
        return self.fc2(F.gelu(self.fc1(x)))


class Block(nn.Module):
    def __init__(self, width, heads, ffn, eps):
        super().__init__()
        self.ln_1 = nn.LayerNorm(width, eps=eps)
        self.attn = nn.MultiheadAttention(width, heads, batch_first=True)
        self.ln_2 = nn.LayerNorm(width, eps=eps)
        self.mlp = Mlp(width, ffn)

    def forward(self, x):
        h = self.ln_1(x)
        x = x + self.attn(h, h, h, need_weights=False)[0]
        return x + self.mlp(self.ln_2(x))


class SceneViT(nn.Module):
    def __init__(self, layers=6, heads=16, width=1024, ffn=4096, latent=1024, pool=5, patch=10, pad_value=1,
                 ln_eps=1e-5):
        super().__init__()
        self.cfg = dict(layers=layers, heads=heads, width=width, ffn=ffn, latent=latent, pool=pool, patch=patch,
                        pad_value=pad_value, ln_eps=ln_eps)
        self.patch_embed = nn.Linear(patch ** 3, width)
        self.cls_token = nn.Parameter(torch.zeros(1, 1, width))
        self.blocks = nn.ModuleList([Block(width, heads, ffn, ln_eps) for _ in range(layers)])
        self.ln_final = nn.LayerNorm(width, eps=ln_eps)
        self.head = nn.Linear(width, 2 * latent)

    @classmethod
    def from_config(cls, cfg):
        out = dict(PAPER_CONFIG)
        for key, value in cfg.items():
            key = key[6:] if key.startswith("scene.") else key
            if key in _INT_KEYS:
                out[key] = int(value)
            elif key == "ln_eps":
                out[key] = float(value)
        return cls(**out)

    def config(self, prefix="scene."):
        """The weight-file metadata (string -> string) the C++ loader reads."""
        meta = {prefix + k: str(v) for k, v in self.cfg.items()}
        meta[prefix + "pos_embedding"] = "sincos3d"
        return meta

    def export_tensors(self, prefix="scene."):
        tensors = {prefix + k: v.detach().cpu().float().numpy().copy() for k, v in self.state_dict().items()}
        return tensors, self.config(prefix)

    @classmethod
    def from_tensors(cls, tensors, metadata, prefix="scene."):
        model = cls.from_config({k: v for k, v in metadata.items() if k.startswith(prefix)})
        state = {k[len(prefix):]: torch.as_tensor(np.asarray(v, np.float32)) for k, v in tensors.items()
                 if k.startswith(prefix)}
        model.load_state_dict(state)
        return model

    def forward(self, grid):
        """(mean, logvar), each (latent,), of one (nx, ny, nz) occupancy grid."""
        c = self.cfg
        patches, counts = voxel_patches(grid, c["pool"], c["patch"], c["pad_value"])
        tokens = self.patch_embed(patches) + sincos3d_position_embedding(counts, c["width"])
        x = torch.cat([self.cls_token[0], tokens], dim=0)[None]
        for block in self.blocks:
            x = block(x)
        out = self.head(self.ln_final(x[0, 0]))
        return out[: c["latent"]], out[c["latent"]:]

    @torch.no_grad()
    def encode(self, grid):
        """The posterior mean as float32 numpy (what the backbone reads)."""
        return self(grid)[0].numpy()
