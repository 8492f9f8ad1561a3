"""The Guo et al. (2022) evaluator networks in PyTorch, written from docs/protocol.md 1.7, with the module
names and state-dict keys of text_mot_match/model/finest.tar. Widths are parameters so a small
configuration can be trained; the defaults are the paper's (HumanML3D: 263-d features).

    movement = MovementConvEncoder(263 - 4, 512, 512)
    motion = MotionEncoderBiGRUCo(512, 1024, 512)
    text = TextEncoderBiGRUCo(300, 15, 512, 512)
    motion_embeddings(movement, motion, features_normalised, lengths)  # input order
"""
import hashlib
import os
import sys

import numpy as np
import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import safetensors_io  # noqa: E402


class MovementConvEncoder(nn.Module):
    def __init__(self, input_size=259, hidden_size=512, output_size=512):
        super().__init__()
        self.main = nn.Sequential(
            nn.Conv1d(input_size, hidden_size, 4, 2, 1),
            nn.Dropout(0.2, inplace=True),
            nn.LeakyReLU(0.2, inplace=True),
            nn.Conv1d(hidden_size, output_size, 4, 2, 1),
            nn.Dropout(0.2, inplace=True),
            nn.LeakyReLU(0.2, inplace=True),
        )
        self.out_net = nn.Linear(output_size, output_size)

    def forward(self, inputs):  # (B, T, C) -> (B, T/4, output_size)
        outputs = self.main(inputs.permute(0, 2, 1)).permute(0, 2, 1)
        return self.out_net(outputs)


class _BiGRUHead(nn.Module):
    def _build(self, input_size, hidden_size, output_size):
        self.input_emb = nn.Linear(input_size, hidden_size)
        self.gru = nn.GRU(hidden_size, hidden_size, batch_first=True, bidirectional=True)
        self.output_net = nn.Sequential(
            nn.Linear(hidden_size * 2, hidden_size),
            nn.LayerNorm(hidden_size),
            nn.LeakyReLU(0.2, inplace=True),
            nn.Linear(hidden_size, output_size),
        )
        self.hidden_size = hidden_size
        self.hidden = nn.Parameter(torch.randn((2, 1, hidden_size), requires_grad=True))

    def _encode(self, inputs, lengths):
        input_embs = self.input_emb(inputs)
        hidden = self.hidden.repeat(1, inputs.shape[0], 1)
        emb = pack_padded_sequence(input_embs, [int(x) for x in lengths], batch_first=True,
                                   enforce_sorted=True)
        _, gru_last = self.gru(emb, hidden)
        return self.output_net(torch.cat([gru_last[0], gru_last[1]], dim=-1))


class MotionEncoderBiGRUCo(_BiGRUHead):
    def __init__(self, input_size=512, hidden_size=1024, output_size=512):
        super().__init__()
        self._build(input_size, hidden_size, output_size)

    def forward(self, inputs, m_lens):  # sorted by m_lens, descending (as the reference)
        return self._encode(inputs, m_lens)


class TextEncoderBiGRUCo(_BiGRUHead):
    def __init__(self, word_size=300, pos_size=15, hidden_size=512, output_size=512):
        super().__init__()
        self.pos_emb = nn.Linear(pos_size, word_size)
        self._build(word_size, hidden_size, output_size)

    def forward(self, word_embs, pos_onehot, cap_lens):  # sorted by cap_lens, descending
        inputs = word_embs + self.pos_emb(pos_onehot)
        return self._encode(inputs, cap_lens)


def make_networks(feature_dim=263, movement_hidden=512, movement_latent=512, motion_hidden=1024,
                  word_dim=300, pos_dim=15, text_hidden=512, embedding_dim=512, seed=0):
    """Randomly initialised (torch default init, seeded) evaluator networks in eval mode."""
    torch.manual_seed(seed)
    movement = MovementConvEncoder(feature_dim - 4, movement_hidden, movement_latent)
    motion = MotionEncoderBiGRUCo(movement_latent, motion_hidden, embedding_dim)
    text = TextEncoderBiGRUCo(word_dim, pos_dim, text_hidden, embedding_dim)
    for m in (movement, motion, text):
        m.eval()
    return movement, motion, text


@torch.no_grad()
def motion_embeddings(movement, motion, features, lengths, padded_length=196, unit_length=4):
    """Reference motion embeddings in INPUT order. features (N, T, D) normalised; each motion is
    zero-padded after its length to padded_length frames, as the T2M dataset does, then sorted by
    length (descending) like EvaluatorModelWrapper.get_co_embeddings, and the result unsorted."""
    features = np.asarray(features, np.float32)
    lengths = np.asarray(lengths, np.int64)
    n, _, d = features.shape
    batch = np.zeros((n, padded_length, d), np.float32)
    for i in range(n):
        batch[i, :lengths[i]] = features[i, :lengths[i]]
    order = np.argsort(-lengths, kind="stable")
    x = torch.from_numpy(batch[order])
    movements = movement(x[..., :-4])
    m_lens = torch.from_numpy(lengths[order] // unit_length)
    emb = motion(movements, m_lens).numpy()
    out = np.empty_like(emb)
    out[order] = emb
    return out


@torch.no_grad()
def text_embeddings(text, word_vectors, pos_onehot, sent_lengths):
    """Reference text embeddings in INPUT order (sorted for packing, then unsorted)."""
    sent_lengths = np.asarray(sent_lengths, np.int64)
    order = np.argsort(-sent_lengths, kind="stable")
    w = torch.from_numpy(np.asarray(word_vectors, np.float32)[order])
    p = torch.from_numpy(np.asarray(pos_onehot, np.float32)[order])
    emb = text(w, p, torch.from_numpy(sent_lengths[order])).numpy()
    out = np.empty_like(emb)
    out[order] = emb
    return out


def state_tensors(movement_encoder, motion_encoder, text_encoder):
    """{"<module>.<state-dict key>": float32 array} for the three modules."""
    out = {}
    for prefix, module in (("movement_encoder", movement_encoder), ("motion_encoder", motion_encoder),
                           ("text_encoder", text_encoder)):
        state = module.state_dict() if isinstance(module, nn.Module) else module
        for key, value in state.items():
            out[f"{prefix}.{key}"] = value.detach().cpu().numpy().astype(np.float32)
    return out


def save_evaluator_safetensors(path, movement_encoder, motion_encoder, text_encoder, mean=None,
                               std=None, metadata=None):
    """Write the evaluator file unihm-eval loads: every tensor as "<module>.<key>" float32, plus
    meta.mean / meta.std (D,) when given. Modules may be nn.Modules or state dicts."""
    tensors = state_tensors(movement_encoder, motion_encoder, text_encoder)
    if (mean is None) != (std is None):
        raise ValueError("give both mean and std, or neither")
    if mean is not None:
        tensors["meta.mean"] = np.asarray(mean, np.float32).reshape(-1)
        tensors["meta.std"] = np.asarray(std, np.float32).reshape(-1)
    safetensors_io.save_file(tensors, path, metadata or {"format": "unihm t2m evaluator"})


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
