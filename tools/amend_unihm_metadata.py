#!/usr/bin/env python3
"""Set `__metadata__` keys of a UniHM weight file without touching its tensors.

    /usr/bin/python3 tools/amend_unihm_metadata.py FILE sampler.floor_height=0.0 --note "why"

For a setting that needs no retraining (sampler.*: guidance scale, floor height). Every tensor keeps its
dtype and bytes (checked by reading the written file back); the change is recorded in the metadata key
training.amendments (a JSON list of {date, set, note}), so the file says it was edited after training.
The new file is written beside it, read back, then renamed over it. Bad input (unreadable or truncated
file, a key=value without '=', a key outside sampler.*, a value that is not a finite number) exits 2
naming the file and the key; nothing is written then.
"""
import argparse
import datetime
import json
import math
import os
import struct
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def fail(path, key, problem):
    print(f"amend_unihm_metadata.py: error: {path}: {key + ': ' if key else ''}{problem}", file=sys.stderr)
    sys.exit(2)


def parse_assignments(path, items):
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            fail(path, item, "expected KEY=VALUE")
        if not key.startswith("sampler."):
            fail(path, key, "only sampler.* settings can change without retraining")
        # every sampler.* setting is a number or a comma-separated list of numbers (rest_joints)
        try:
            numbers = [float(x) for x in value.split(",")]
        except ValueError:
            numbers = []
        if not numbers or not all(math.isfinite(x) for x in numbers):
            fail(path, key, f"'{value}' is not a finite number (or a comma-separated list of them)")
        out[key] = value
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="UniHM weight file (.safetensors), rewritten in place")
    p.add_argument("set", nargs="+", help="KEY=VALUE metadata assignments (sampler.* keys)")
    p.add_argument("--note", default="", help="why, recorded with the change")
    args = p.parse_args()
    sys.path.insert(0, str(ROOT / "tests"))
    import numpy as np
    from reference import safetensors_io

    changes = parse_assignments(args.file, args.set)
    try:
        tensors, meta = safetensors_io.load_file(args.file)
    except (OSError, ValueError, KeyError, struct.error) as e:  # unreadable, truncated, bad header
        fail(args.file, "", f"cannot read as safetensors ({e})")
    meta = dict(meta or {})
    history = json.loads(meta.get("training.amendments", "[]"))
    history.append({"date": datetime.date.today().isoformat(), "set": changes, "note": args.note})
    meta.update(changes)
    meta["training.amendments"] = json.dumps(history, sort_keys=True)
    temp = pathlib.Path(args.file).with_name(pathlib.Path(args.file).name + ".amend.tmp")
    try:
        safetensors_io.save_file(tensors, str(temp), meta)
        back, back_meta = safetensors_io.load_file(str(temp))
        same = back.keys() == tensors.keys() and all(
            back[k].dtype == tensors[k].dtype and np.array_equal(back[k], tensors[k]) for k in tensors)
        if not same or any(back_meta.get(k) != v for k, v in changes.items()):
            fail(args.file, "", "the rewritten file does not read back with the same tensors and keys")
        os.replace(temp, args.file)
    finally:
        if temp.exists():
            temp.unlink()
    print(f"{args.file}: set {', '.join(f'{k}={v}' for k, v in changes.items())} ({len(tensors)} tensors unchanged)")


if __name__ == "__main__":
    main()
