#!/usr/bin/env python3
"""Convert the Guo et al. evaluator checkpoint (text_mot_match/model/finest.tar) to the safetensors
file unihm-eval loads (evaluator/features/t2m_evaluator.hpp).

    convert_t2m_evaluator.py finest.tar out.safetensors [--mean t2m_mean.npy --std t2m_std.npy]
    convert_t2m_evaluator.py kit/text_mot_match/model/finest.tar kit.safetensors \
        --mean kit_mean.npy --std kit_std.npy --dataset kit

The checkpoint is a torch.save dict with the module state dicts `movement_encoder`, `text_encoder`
and `motion_encoder` (optimiser states and the rest are ignored). Every tensor is written float32 as
"<module>.<state-dict key>"; --mean/--std (the evaluator's normalisation statistics, 263 values for
HumanML3D, 251 for KIT-ML) become meta.mean / meta.std. Metadata: source file name, its sha256, epoch,
dataset. The dataset follows from the movement encoder's input width (dim_pose - 4: 259 HumanML3D
't2m', 247 KIT-ML 'kit'); --dataset checks it, and the mean/std length, against the checkpoint.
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
# dim_pose of the reference's datasets (networks/evaluator_wrapper.py); the conv reads dim_pose - 4.
DIM_POSE = {"t2m": 263, "kit": 251}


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


def dataset_of(tensors, checkpoint, dataset=None):
    """The dataset whose features the movement encoder reads, checked against `dataset` if given."""
    key = "movement_encoder.main.0.weight"
    if key not in tensors or len(tensors[key].shape) != 3:
        raise ValueError(f"{checkpoint}: no 3-d '{key}' (Conv1d) in the movement encoder")
    width = tensors[key].shape[1]
    found = next((name for name, d in DIM_POSE.items() if d - 4 == width), None)
    if dataset is not None and found != dataset:
        raise ValueError(f"{checkpoint}: the movement encoder reads {width} features (dim_pose {width + 4}); "
                         f"--dataset {dataset} needs {DIM_POSE[dataset] - 4} (dim_pose {DIM_POSE[dataset]})"
                         + (f": this is a '{found}' checkpoint, give --dataset {found}" if found else ""))
    return found or f"dim_pose {width + 4}"


def convert(checkpoint, out, mean=None, std=None, dataset=None):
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
    found = dataset_of(tensors, checkpoint, dataset)
    dim_pose = tensors["movement_encoder.main.0.weight"].shape[1] + 4
    if (mean is None) != (std is None):
        raise ValueError("give --mean and --std together")
    if mean is not None:
        m = np.load(mean).astype(np.float32).reshape(-1)
        s = np.load(std).astype(np.float32).reshape(-1)
        if m.shape != s.shape:
            raise ValueError(f"mean {m.shape} and std {s.shape} differ in shape")
        if m.shape[0] != dim_pose:
            hint = {263: " (HumanML3D's: use kit_mean.npy / kit_std.npy for KIT-ML)",
                    251: " (KIT-ML's: use t2m_mean.npy / t2m_std.npy for HumanML3D)"}.get(m.shape[0], "")
            raise ValueError(f"{mean}: {m.shape[0]} values{hint}, but the checkpoint's features have "
                             f"{dim_pose} ({found})")
        tensors["meta.mean"] = m
        tensors["meta.std"] = s
    metadata = {
        "format": "unihm t2m evaluator",
        "source": os.path.basename(checkpoint),
        "source_sha256": sha256_of(checkpoint),
        "epoch": str(ckpt.get("epoch", "")),
        "dataset": found,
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
    p.add_argument("--dataset", choices=sorted(DIM_POSE),
                   help="check the checkpoint is this dataset's: t2m (HumanML3D, 263) or kit (KIT-ML, 251)")
    a = p.parse_args(argv)
    try:
        tensors, _ = convert(a.checkpoint, a.out, a.mean, a.std, a.dataset)
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.out}: {len(tensors)} tensors")
    return 0


if __name__ == "__main__":
    sys.exit(main())
