#!/usr/bin/env python3
"""Convert the Guo et al. evaluator checkpoint (text_mot_match/model/finest.tar) to the safetensors
file unihm-eval loads (evaluator/features/t2m_evaluator.hpp).

    convert_t2m_evaluator.py finest.tar out.safetensors [--mean t2m_mean.npy --std t2m_std.npy]

The checkpoint is a torch.save dict with the module state dicts `movement_encoder`, `text_encoder`
and `motion_encoder` (optimiser states and the rest are ignored). Every tensor is written float32 as
"<module>.<state-dict key>"; --mean/--std (the evaluator's normalisation statistics, 263 values for
HumanML3D) become meta.mean / meta.std. Metadata: source file name, its sha256, epoch.
"""
import argparse
import hashlib
import json
import os
import struct
import sys
import tempfile

import numpy as np

MODULES = ("movement_encoder", "motion_encoder", "text_encoder")


def sha256_of(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_safetensors(path, tensors, metadata):
    """Minimal safetensors writer (float32 only), atomic: temporary file then rename."""
    header = {"__metadata__": {str(k): str(v) for k, v in metadata.items()}}
    blobs, offset = [], 0
    for name, a in tensors.items():
        data = np.ascontiguousarray(a, dtype="<f4").tobytes()
        header[name] = {"dtype": "F32", "shape": list(np.shape(a)),
                        "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    fd, temp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(struct.pack("<Q", len(text)))
            f.write(text)
            for b in blobs:
                f.write(b)
        os.replace(temp, path)
    except BaseException:
        if os.path.exists(temp):
            os.remove(temp)
        raise


def convert(checkpoint, out, mean=None, std=None):
    import torch  # only the conversion needs torch

    ckpt = torch.load(checkpoint, map_location="cpu")
    if not isinstance(ckpt, dict):
        raise ValueError(f"{checkpoint}: not a torch.save dict")
    tensors = {}
    for module in MODULES:
        if module not in ckpt:
            raise ValueError(f"{checkpoint}: no '{module}' state dict")
        for key, value in ckpt[module].items():
            if not torch.is_tensor(value):
                continue
            tensors[f"{module}.{key}"] = value.detach().cpu().float().numpy()
    if (mean is None) != (std is None):
        raise ValueError("give --mean and --std together")
    if mean is not None:
        m = np.load(mean).astype(np.float32).reshape(-1)
        s = np.load(std).astype(np.float32).reshape(-1)
        if m.shape != s.shape:
            raise ValueError(f"mean {m.shape} and std {s.shape} differ in shape")
        tensors["meta.mean"] = m
        tensors["meta.std"] = s
    metadata = {
        "format": "unihm t2m evaluator",
        "source": os.path.basename(checkpoint),
        "source_sha256": sha256_of(checkpoint),
        "epoch": str(ckpt.get("epoch", "")),
    }
    if mean is not None:
        metadata["mean_source"] = os.path.basename(mean)
        metadata["std_source"] = os.path.basename(std)
    write_safetensors(out, tensors, metadata)
    return tensors, metadata


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("checkpoint", help="finest.tar (torch.save dict)")
    p.add_argument("out", help="output .safetensors")
    p.add_argument("--mean", help="evaluator mean .npy (e.g. t2m_mean.npy)")
    p.add_argument("--std", help="evaluator std .npy (e.g. t2m_std.npy)")
    a = p.parse_args(argv)
    try:
        tensors, _ = convert(a.checkpoint, a.out, a.mean, a.std)
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.out}: {len(tensors)} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
