"""PyTorch twin of the UniHM LFQ-VAE (model/lfq_vae.hpp, model/lfq.hpp).

Plain torch.nn modules, channel-first inside (B, C, T) as PyTorch's Conv1d wants; the public methods take
and return batch-first, time-major tensors (B, T, D) or (T, D). state_dict names are the C++ tensor names
without the "vae." prefix; `export_tensors()` gives {name: float32 numpy} + the metadata the C++ loader reads.

Design (the paper gives only the outline; see lfq_vae.hpp for the same text):
  encoder: (x - mean) / std -> act(in_conv k3) -> per stage: down (k4 s2 p1), res blocks -> x += MHA(LN(x))
           -> out_conv k3 -> z (T / 2^stages, code_dim)
  decoder: act(in_conv k3) -> x += MHA(LN(x)) -> per stage (lowest resolution first): res blocks, nearest x2,
           up_conv k3 -> act(out_conv1 k3) -> out_conv2 k3 -> x std + mean
  ResBlock: x + conv2_k1(act(conv1_k3_dilated(act(x)))), dilations growth^(n-1-j) (largest first).
  LFQ: q = +1 if z > 0 else -1; bit d = (z_d > 0); index = sum_d bit_d 2^d ("lsb_first") or 2^(D-1-d).
Training pieces (straight-through quantiser, commitment and entropy losses) are functions below.
"""

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

PAPER_CONFIG = {
    "input_dim": 63, "width": 128, "multipliers": (1, 2, 4), "res_blocks": 2, "dilation_growth": 3,
    "attention_heads": 8, "code_dim": 13, "bit_order": "lsb_first", "activation": "relu",
}
_INT_KEYS = ("input_dim", "width", "res_blocks", "dilation_growth", "attention_heads", "code_dim")
_ACTIVATIONS = {"relu": nn.ReLU, "silu": nn.SiLU, "gelu": nn.GELU}
BIT_ORDERS = ("lsb_first", "msb_first")


# ------------------------------------------------------------------------------------------------
# Lookup-free quantisation

def lfq_bit_weights(code_dim, bit_order="lsb_first", device=None):
    """Integer weight of each latent dimension's bit: 2^d (lsb_first) or 2^(D-1-d) (msb_first)."""
    if bit_order not in BIT_ORDERS:
        raise ValueError(f"bit_order {bit_order!r} is not one of {BIT_ORDERS}")
    exponents = torch.arange(code_dim, device=device)
    if bit_order == "msb_first":
        exponents = code_dim - 1 - exponents
    return torch.pow(2, exponents).long()


def lfq_quantize(z):
    """sign(z) with 0 -> -1 (z > 0 is +1)."""
    return torch.where(z > 0, torch.ones_like(z), -torch.ones_like(z))


def lfq_indices(z, bit_order="lsb_first"):
    """Token index of each latent vector (last axis = code_dim)."""
    return ((z > 0).long() * lfq_bit_weights(z.shape[-1], bit_order, z.device)).sum(-1)


def lfq_codes(indices, code_dim, bit_order="lsb_first"):
    """The +-1 code vectors (..., code_dim) of token indices."""
    indices = torch.as_tensor(indices, dtype=torch.long)
    if indices.numel() and (indices.min() < 0 or indices.max() >= 2 ** code_dim):
        raise ValueError(f"token outside [0, {2 ** code_dim})")
    bits = torch.div(indices[..., None], lfq_bit_weights(code_dim, bit_order, indices.device),
                     rounding_mode="floor") % 2
    return bits.float() * 2 - 1


def straight_through(z):
    """Quantised forward value, identity gradient (the LFQ training quantiser)."""
    return z + (lfq_quantize(z) - z).detach()


def commitment_loss(z):
    """Mean squared distance of the latent to its (fixed) quantised value."""
    return F.mse_loss(z, lfq_quantize(z).detach())


def entropy_loss(z, temperature=0.01, codebook_weight=1.0):
    """MAGVIT-v2's LFQ entropy penalty: E[H(q(c|z))] - codebook_weight H(E[q(c|z)]).

    q(c|z) = softmax_c(-||z - c||^2 / temperature) over all 2^D codes; it factorises over dimensions,
    q(c_d = +1 | z) = sigmoid(4 z_d / temperature). Returns (loss, per-sample entropy, codebook entropy), nats.
    The codebook entropy enumerates all 2^D codes (N x 2^D log-probabilities): keep N in the thousands.
    """
    flat = z.reshape(-1, z.shape[-1])
    logit = 4.0 * flat / temperature
    log_p1, log_p0 = F.logsigmoid(logit), F.logsigmoid(-logit)
    sample_entropy = -(log_p1.exp() * log_p1 + log_p0.exp() * log_p0).sum(-1).mean()
    bits = (lfq_codes(torch.arange(2 ** flat.shape[-1], device=z.device), flat.shape[-1]) > 0).float()
    log_q = log_p1 @ bits.T + log_p0 @ (1 - bits).T  # (N, 2^D), any fixed bit order gives the same entropy
    mean_q = log_q.exp().mean(0)
    codebook_entropy = -(mean_q * torch.log(mean_q.clamp_min(1e-30))).sum()
    return sample_entropy - codebook_weight * codebook_entropy, sample_entropy, codebook_entropy


# ------------------------------------------------------------------------------------------------
# Network

class ResBlock(nn.Module):
    """Pre-activation residual block: x + conv2_k1(act(conv1_k3_dilated(act(x))))."""

    def __init__(self, channels, dilation, activation):
        super().__init__()
        self.conv1 = nn.Conv1d(channels, channels, 3, padding=dilation, dilation=dilation)
        self.conv2 = nn.Conv1d(channels, channels, 1)
        self.act = _ACTIVATIONS[activation]()

    def forward(self, x):
        return x + self.conv2(self.act(self.conv1(self.act(x))))


def _res_blocks(channels, cfg):
    n = cfg["res_blocks"]
    return nn.ModuleList(ResBlock(channels, cfg["dilation_growth"] ** (n - 1 - j), cfg["activation"])
                         for j in range(n))


def _attend(norm, attn, x):
    """x (B, C, T) += self-attention over time of LayerNorm(x) (no mask, no positions)."""
    h = norm(x.transpose(1, 2))
    out, _ = attn(h, h, h, need_weights=False)
    return x + out.transpose(1, 2)


class EncoderStage(nn.Module):
    def __init__(self, in_channels, channels, cfg):
        super().__init__()
        self.down = nn.Conv1d(in_channels, channels, 4, stride=2, padding=1)
        self.blocks = _res_blocks(channels, cfg)

    def forward(self, x):
        x = self.down(x)
        for block in self.blocks:
            x = block(x)
        return x


class DecoderStage(nn.Module):
    def __init__(self, channels, out_channels, cfg):
        super().__init__()
        self.blocks = _res_blocks(channels, cfg)
        self.up_conv = nn.Conv1d(channels, out_channels, 3, padding=1)

    def forward(self, x):
        for block in self.blocks:
            x = block(x)
        return self.up_conv(F.interpolate(x, scale_factor=2, mode="nearest"))


def _channels(cfg):
    return [cfg["width"] * m for m in cfg["multipliers"]]


class Encoder(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        ch = _channels(cfg)
        self.in_conv = nn.Conv1d(cfg["input_dim"], ch[0], 3, padding=1)
        self.act = _ACTIVATIONS[cfg["activation"]]()
        self.stages = nn.ModuleList(EncoderStage(ch[max(s - 1, 0)], ch[s], cfg) for s in range(len(ch)))
        self.heads = cfg["attention_heads"]
        if self.heads:
            self.attn_norm = nn.LayerNorm(ch[-1])
            self.attn = nn.MultiheadAttention(ch[-1], self.heads, batch_first=True)
        self.out_conv = nn.Conv1d(ch[-1], cfg["code_dim"], 3, padding=1)

    def forward(self, x):  # (B, input_dim, T) normalised -> (B, code_dim, T / 2^stages)
        x = self.act(self.in_conv(x))
        for stage in self.stages:
            x = stage(x)
        if self.heads:
            x = _attend(self.attn_norm, self.attn, x)
        return self.out_conv(x)


class Decoder(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        ch = _channels(cfg)
        self.in_conv = nn.Conv1d(cfg["code_dim"], ch[-1], 3, padding=1)
        self.act = _ACTIVATIONS[cfg["activation"]]()
        self.heads = cfg["attention_heads"]
        if self.heads:
            self.attn_norm = nn.LayerNorm(ch[-1])
            self.attn = nn.MultiheadAttention(ch[-1], self.heads, batch_first=True)
        # stages[i] runs at the i-th lowest resolution, mirroring encoder stage s = n - 1 - i
        self.stages = nn.ModuleList(DecoderStage(ch[s], ch[max(s - 1, 0)], cfg) for s in reversed(range(len(ch))))
        self.out_conv1 = nn.Conv1d(ch[0], ch[0], 3, padding=1)
        self.out_conv2 = nn.Conv1d(ch[0], cfg["input_dim"], 3, padding=1)

    def forward(self, q):  # (B, code_dim, K) -> (B, input_dim, K 2^stages) normalised
        x = self.act(self.in_conv(q))
        if self.heads:
            x = _attend(self.attn_norm, self.attn, x)
        for stage in self.stages:
            x = stage(x)
        return self.out_conv2(self.act(self.out_conv1(x)))


def _parse_config(cfg):
    """A config from keyword values or from weight-file metadata (keys with or without 'vae.', strings)."""
    out = dict(PAPER_CONFIG)
    for key, value in cfg.items():
        key = key[4:] if key.startswith("vae.") else key
        if key in _INT_KEYS:
            out[key] = int(value)
        elif key == "multipliers":
            out[key] = tuple(int(v) for v in (value.split(",") if isinstance(value, str) else value))
        elif key in ("bit_order", "activation"):
            out[key] = str(value)
    if out["bit_order"] not in BIT_ORDERS:
        raise ValueError(f"bit_order {out['bit_order']!r} is not one of {BIT_ORDERS}")
    if out["activation"] not in _ACTIVATIONS:
        raise ValueError(f"activation {out['activation']!r} is not one of {sorted(_ACTIVATIONS)}")
    return out


class LfqVae(nn.Module):
    def __init__(self, **config):
        super().__init__()
        self.cfg = _parse_config(config)
        d = self.cfg["input_dim"]
        self.register_buffer("mean", torch.zeros(d))
        self.register_buffer("std", torch.ones(d))
        self.encoder = Encoder(self.cfg)
        self.decoder = Decoder(self.cfg)

    @classmethod
    def from_config(cls, cfg):
        return cls(**_parse_config(cfg))

    @property
    def frames_per_token(self):
        return 2 ** len(self.cfg["multipliers"])

    @property
    def num_codes(self):
        return 2 ** self.cfg["code_dim"]

    def config(self, prefix="vae."):
        """The weight-file metadata (string -> string) the C++ loader reads."""
        c = self.cfg
        meta = {k: str(c[k]) for k in _INT_KEYS}
        meta.update(multipliers=",".join(str(m) for m in c["multipliers"]), bit_order=c["bit_order"],
                    activation=c["activation"], attention_norm="layernorm",
                    frames_per_token=str(self.frames_per_token), codes=str(self.num_codes))
        return {prefix + k: v for k, v in meta.items()}

    def export_tensors(self, prefix="vae."):
        """({prefix + state-dict name: float32 numpy}, metadata) for a safetensors file."""
        tensors = {prefix + k: v.detach().cpu().float().numpy().copy() for k, v in self.state_dict().items()}
        return tensors, self.config(prefix)

    @classmethod
    def from_tensors(cls, tensors, metadata, prefix="vae."):
        """The inverse of export_tensors (e.g. from tests/reference/safetensors_io.load_file)."""
        model = cls.from_config({k: v for k, v in metadata.items() if k.startswith(prefix)})
        state = {k[len(prefix):]: torch.as_tensor(np.asarray(v, np.float32)) for k, v in tensors.items()
                 if k.startswith(prefix)}
        model.load_state_dict(state)
        return model

    @staticmethod
    def _batched(x):
        x = torch.as_tensor(x, dtype=torch.float32)
        return (x[None], True) if x.dim() == 2 else (x, False)

    def encode_latent(self, motion):
        """(B, T, D) or (T, D) motion -> (B, T / 8, code_dim) latent before quantisation."""
        x, single = self._batched(motion)
        if x.shape[1] == 0 or x.shape[1] % self.frames_per_token:
            raise ValueError(f"{x.shape[1]} frames is not a positive multiple of {self.frames_per_token}")
        z = self.encoder(((x - self.mean) / self.std).transpose(1, 2)).transpose(1, 2)
        return z[0] if single else z

    def encode(self, motion):
        return lfq_indices(self.encode_latent(motion), self.cfg["bit_order"])

    def decode_codes(self, codes):
        """(B, K, code_dim) or (K, code_dim) code vectors -> (B, 8 K, D) motion."""
        q, single = self._batched(codes)
        x = self.decoder(q.transpose(1, 2)).transpose(1, 2) * self.std + self.mean
        return x[0] if single else x

    def decode(self, tokens):
        return self.decode_codes(lfq_codes(tokens, self.cfg["code_dim"], self.cfg["bit_order"]))

    def forward(self, motion):
        """Training pass: (reconstruction, latent z, straight-through codes q, token indices)."""
        z = self.encode_latent(motion)
        q = straight_through(z)
        return self.decode_codes(q), z, q, lfq_indices(z.detach(), self.cfg["bit_order"])
