"""Reference twin of model/clip_text: OpenAI CLIP's text tower as plain torch.nn modules.

State-dict names are OpenAI's (token_embedding.weight, positional_embedding,
transformer.resblocks.{i}.{ln_1, attn, ln_2, mlp.c_fc, mlp.c_proj}, ln_final, text_projection) and are
written under "text.". The forward runs the FULL context with the causal mask, as CLIP does, and pools
at ids.argmax(-1); it never skips positions.
"""
import collections
import math

import numpy as np
import torch
from torch import nn


class QuickGELU(nn.Module):
    def forward(self, x):
        return x * torch.sigmoid(1.702 * x)


class ResidualAttentionBlock(nn.Module):
    def __init__(self, width, heads):
        super().__init__()
        self.attn = nn.MultiheadAttention(width, heads, batch_first=True)
        self.ln_1 = nn.LayerNorm(width)
        self.mlp = nn.Sequential(collections.OrderedDict([
            ("c_fc", nn.Linear(width, 4 * width)), ("gelu", QuickGELU()), ("c_proj", nn.Linear(4 * width, width))]))
        self.ln_2 = nn.LayerNorm(width)

    def forward(self, x, mask):
        h = self.ln_1(x)
        x = x + self.attn(h, h, h, need_weights=False, attn_mask=mask)[0]
        return x + self.mlp(self.ln_2(x))


class Transformer(nn.Module):
    def __init__(self, width, layers, heads):
        super().__init__()
        self.resblocks = nn.ModuleList([ResidualAttentionBlock(width, heads) for _ in range(layers)])


class ClipTextTower(nn.Module):
    def __init__(self, vocab=49408, context=77, width=512, layers=12, heads=8, embed_dim=512):
        super().__init__()
        self.token_embedding = nn.Embedding(vocab, width)
        self.positional_embedding = nn.Parameter(torch.zeros(context, width))
        self.transformer = Transformer(width, layers, heads)
        self.ln_final = nn.LayerNorm(width)
        self.text_projection = nn.Parameter(torch.zeros(width, embed_dim))

    def randomize(self, seed):
        """CLIP's initialisation scales plus perturbed LayerNorms / biases, so every weight matters."""
        g = torch.Generator().manual_seed(seed)
        width = self.ln_final.weight.numel()
        layers = len(self.transformer.resblocks)
        proj_std = width ** -0.5 * (2 * layers) ** -0.5
        with torch.no_grad():
            for name, p in self.named_parameters():
                if name.endswith("ln_1.weight") or name.endswith("ln_2.weight") or name == "ln_final.weight":
                    std, mean = 0.1, 1.0
                elif name.endswith("bias"):
                    std, mean = 0.02, 0.0
                elif "token_embedding" in name:
                    std, mean = 0.02, 0.0
                elif "positional" in name:
                    std, mean = 0.01, 0.0
                elif "in_proj_weight" in name or name == "text_projection":
                    std, mean = width ** -0.5, 0.0
                elif "c_fc" in name:
                    std, mean = (2 * width) ** -0.5, 0.0
                else:  # out_proj, c_proj
                    std, mean = proj_std, 0.0
                p.copy_(torch.randn(p.shape, generator=g) * std + mean)
        return self

    def forward(self, ids):
        n, ctx = ids.shape
        x = self.token_embedding(ids) + self.positional_embedding[:ctx]
        mask = torch.full((ctx, ctx), float("-inf")).triu(1)
        for block in self.transformer.resblocks:
            x = block(x, mask)
        x = self.ln_final(x)
        return x[torch.arange(n), ids.argmax(dim=-1)] @ self.text_projection


def save(tower, path, dtype=np.float32, prefix="text.", metadata=None):
    from reference.safetensors_io import save_file  # tests/ is on sys.path (tests/conftest.py)
    tensors = {prefix + k: v.detach().numpy().astype(dtype) for k, v in tower.state_dict().items()}
    meta = {"unihm.format": "1", "text.encoder": "clip", "text.layers": str(len(tower.transformer.resblocks)),
            "text.heads": str(tower.transformer.resblocks[0].attn.num_heads)}
    meta.update(metadata or {})
    save_file(tensors, path, meta)


def load(path, prefix="text."):
    from reference.safetensors_io import load_file
    tensors, meta = load_file(path)
    sd = {k[len(prefix):]: torch.from_numpy(np.asarray(v, dtype=np.float32)) for k, v in tensors.items()
          if k.startswith(prefix)}
    vocab, width = sd["token_embedding.weight"].shape
    tower = ClipTextTower(vocab=vocab, context=sd["positional_embedding"].shape[0], width=width,
                          layers=int(meta["text.layers"]), heads=int(meta["text.heads"]),
                          embed_dim=sd["text_projection"].shape[1])
    tower.load_state_dict(sd)
    return tower.eval()


class ClipTextEncoderTorch:
    """Reference tokenizer + tower: encode(texts) -> (n, embed_dim) float32 numpy."""

    def __init__(self, weights_path, bpe_path):
        from .bpe import BpeTokenizer
        self.tower = load(weights_path)
        self.tokenizer = BpeTokenizer(bpe_path)

    def encode(self, texts):
        ids = torch.from_numpy(self.tokenizer.tokenize(texts, self.tower.positional_embedding.shape[0]))
        with torch.no_grad():
            return self.tower(ids).numpy()
