"""Reference twin of model/builtin_text_encoder: the built-in word-vocabulary Transformer in torch.

Names under "builtin_text.": token_embedding.weight, positional_embedding, layers.{i}.{ln_1, attn,
ln_2, fc1, fc2}, ln_final, proj; vocabulary in the metadata "builtin_text.vocab". Batches are padded
and masked with key_padding_mask (the C++ runs each caption at its own length).
"""
import re

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

CLS, UNK, PAD = 0, 1, 0


def words(text):
    """ASCII-lowercased runs of [a-z0-9'] and non-ASCII characters."""
    lowered = "".join(c.lower() if c < "\x80" else c for c in text)
    return re.findall(r"[a-z0-9'\u0080-\U0010ffff]+", lowered)


class Block(nn.Module):
    def __init__(self, width, heads, ffn):
        super().__init__()
        self.ln_1 = nn.LayerNorm(width)
        self.attn = nn.MultiheadAttention(width, heads, batch_first=True)
        self.ln_2 = nn.LayerNorm(width)
        self.fc1 = nn.Linear(width, ffn)
        self.fc2 = nn.Linear(ffn, width)

    def forward(self, x, pad):
        h = self.ln_1(x)
        x = x + self.attn(h, h, h, need_weights=False, key_padding_mask=pad)[0]
        return x + self.fc2(F.gelu(self.fc1(self.ln_2(x))))


class BuiltinTextModel(nn.Module):
    def __init__(self, vocab_words, width=128, layers=2, heads=4, ffn=256, max_words=32, out_dim=128):
        super().__init__()
        self.vocab_words = list(vocab_words)
        self.index = {w: 2 + i for i, w in enumerate(self.vocab_words)}
        self.heads, self.max_words = heads, max_words
        self.token_embedding = nn.Embedding(2 + len(self.vocab_words), width)
        self.positional_embedding = nn.Parameter(torch.zeros(max_words + 1, width))
        self.layers = nn.ModuleList([Block(width, heads, ffn) for _ in range(layers)])
        self.ln_final = nn.LayerNorm(width)
        self.proj = nn.Linear(width, out_dim)

    def randomize(self, seed):
        g = torch.Generator().manual_seed(seed)
        with torch.no_grad():
            for name, p in self.named_parameters():
                if name.endswith("weight") and p.dim() == 1:  # LayerNorm gains
                    p.copy_(1 + 0.1 * torch.randn(p.shape, generator=g))
                elif p.dim() == 1:
                    p.copy_(0.05 * torch.randn(p.shape, generator=g))
                else:
                    p.copy_(torch.randn(p.shape, generator=g) * p.shape[-1] ** -0.5)
        return self

    def tokenize(self, text):
        return [CLS] + [self.index.get(w, UNK) for w in words(text)][: self.max_words]

    def forward(self, texts):
        seqs = [self.tokenize(t) for t in texts]
        length = max(len(s) for s in seqs)
        ids = torch.tensor([s + [PAD] * (length - len(s)) for s in seqs])
        pad = torch.tensor([[False] * len(s) + [True] * (length - len(s)) for s in seqs])
        x = self.token_embedding(ids) + self.positional_embedding[:length]
        for block in self.layers:
            x = block(x, pad)
        return self.proj(self.ln_final(x[:, 0]))


def save(model, path, dtype=np.float32):
    from reference.safetensors_io import save_file
    tensors = {"builtin_text." + k: v.detach().numpy().astype(dtype) for k, v in model.state_dict().items()}
    meta = {"unihm.format": "1", "text.encoder": "builtin", "builtin_text.vocab": " ".join(model.vocab_words),
            "builtin_text.heads": str(model.heads), "builtin_text.layers": str(len(model.layers)),
            "builtin_text.max_words": str(model.max_words)}
    save_file(tensors, path, meta)
