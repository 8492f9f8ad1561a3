#!/usr/bin/env python3
"""The sampled metrics of a UniHM training run per epoch: each snapshot that
`tools/train_unihm.py --snapshot-epochs` wrote is sampled and scored on the validation split of the
embedded benchmark (`unihm-eval demo --benchmark-seed 7`, so the test split's numbers stay unseen),
and the UniHM row's Table II (hoi) or Table III (scene) metrics are drawn against the epoch, with
the issue's target and ground truth as dashed lines. It answers "would more epochs reach the target?".

    /usr/bin/python3 tools/train_unihm.py --task hoi --vae-from model/weights/unihm_synthetic_hoi.safetensors \\
        --snapshot-epochs 5,10,15,20,25,30,35,40 --out /tmp/run/unihm_synthetic_hoi.safetensors
    /usr/bin/python3 tools/snapshot_curves.py --table hoi /tmp/run/unihm_synthetic_hoi_epoch*.safetensors \\
        --out model/weights/logs/unihm_synthetic_hoi_metric_curves.html

Each snapshot's scores are kept in <out>.json, so a second call only scores new snapshots.
"""
import argparse
import html
import json
import pathlib
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import training_curves  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
EPOCH = re.compile(r"_epoch(\d+)\.safetensors$")

# metric key in the results JSON -> (label, target as (relation, value or a multiple of ground truth))
TARGETS = {
    "hoi": [("r_precision_top3", "R@3", None), ("fid", "FID", None),
            ("collision_object", "Collision", ("<=", 0.10, None)),
            ("contact_ratio", "Contact", (">=", 0.95, None)),
            ("contact_chois", "C%", (">=", 0.8, None)),
            ("foot_sliding", "foot sliding (mm / frame)", ("<=", None, 3.0))],
    "scene": [("r_precision_top3", "R@3", (">=", None, 0.9)), ("fid", "FID", None),
              ("collision_scene", "Collision_s", ("<=", 0.005, None)),
              ("collision_scene_frames", "colliding frames", None),
              ("foot_sliding", "foot sliding (mm / frame)", ("<=", None, 2.0))],
}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("snapshots", nargs="+", help="<stem>_epoch<E>.safetensors files of one run")
    p.add_argument("--table", choices=sorted(TARGETS), required=True)
    p.add_argument("--out", required=True, help="the HTML page; the scores go to <out>.json")
    p.add_argument("--build-dir", default="build")
    p.add_argument("--benchmark-seed", type=int, default=7, help="7: the validation split (the demo's test split is 2024)")
    p.add_argument("--replications", type=int, default=3)
    return p.parse_args(argv)


def score(cli, table, path, args):
    """{metric: mean} of the UniHM row and of ground truth on the validation split."""
    with tempfile.TemporaryDirectory() as tmp:
        other = "--no-scene" if table == "hoi" else "--no-hoi"
        cmd = [str(cli), "demo", "--quiet", "--benchmark-seed", str(args.benchmark_seed), "--replications",
               str(args.replications), other, "--unihm", "", f"--unihm-{table}", str(path),
               "--out", str(pathlib.Path(tmp) / "demo.json")]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            raise SystemExit(f"snapshot_curves: {path}: unihm-eval demo exited {run.returncode}:\n{run.stderr}")
        rows = json.loads((pathlib.Path(tmp) / f"demo_{table}.json").read_text())["rows"]
    pick = lambda name: {k: v["mean"] for k, v in next(r for r in rows if r["model"] == name)["metrics"].items()
                         if isinstance(v, dict) and "mean" in v}
    return {"unihm": pick("UniHM (built-in)"), "ground_truth": pick("ground truth")}


def levels(table, gt):
    """{panel label: [(label, y, colour)]}: each target (absolute or a multiple of ground truth) and ground truth."""
    out = {}
    for key, label, target in TARGETS[table]:
        lines = [("ground truth", gt[key], "#2ca02c")]
        if target:
            rel, value, times = target
            y = value if value is not None else times * gt[key]
            lines.append((f"target {rel} {y:.3g}", y, "#d62728"))
        out[label] = lines
    return out


def main(argv=None):
    args = parse_args(argv)
    cli = pathlib.Path(args.build_dir).resolve() / "unihm-eval"
    if not cli.exists():
        print(f"snapshot_curves: {cli}: not built (cmake --build {args.build_dir})", file=sys.stderr)
        return 2
    snaps = []
    for s in args.snapshots:
        m = EPOCH.search(s)
        if not m or not pathlib.Path(s).is_file():
            print(f"snapshot_curves: {s}: not a <stem>_epoch<E>.safetensors file", file=sys.stderr)
            return 2
        snaps.append((int(m.group(1)), pathlib.Path(s)))
    cache_path = pathlib.Path(args.out + ".json")
    cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    key = f"{args.table} seed {args.benchmark_seed} x{args.replications}"
    done = cache.setdefault(key, {})
    for i, (epoch, path) in enumerate(sorted(snaps)):
        if str(epoch) in done:
            continue
        t0 = time.time()
        done[str(epoch)] = score(cli, args.table, path, args)
        cache_path.write_text(json.dumps(cache, indent=1, sort_keys=True))
        print(f"[{i + 1}/{len(snaps)}] epoch {epoch}: "
              + ", ".join(f"{lab} {done[str(epoch)]['unihm'][k]:.3f}" for k, lab, _ in TARGETS[args.table])
              + f" ({time.time() - t0:.0f} s)", flush=True)
    epochs = sorted(int(e) for e in done)
    gt = done[str(epochs[-1])]["ground_truth"]
    series = {lab: [(e, done[str(e)]["unihm"][k]) for e in epochs] for k, lab, _ in TARGETS[args.table]}
    note = (f"<p>UniHM (built-in) row per training epoch, validation split (<code>unihm-eval demo --benchmark-seed "
            f"{args.benchmark_seed} --replications {args.replications}</code>); red: the target, green: ground "
            f"truth. Snapshots: {html.escape(', '.join(str(p) for _, p in sorted(snaps)))}.</p>")
    training_curves.write_html(series, args.out, f"UniHM {args.table}: sampled metrics per epoch",
                               levels(args.table, gt), note)
    print("| epoch | " + " | ".join(lab for _, lab, _ in TARGETS[args.table]) + " |")
    print("| --- " * (len(TARGETS[args.table]) + 1) + "|")
    for e in epochs:
        print(f"| {e} | " + " | ".join(f"{done[str(e)]['unihm'][k]:.3f}" for k, _, _ in TARGETS[args.table]) + " |")
    print("| ground truth | " + " | ".join(f"{gt[k]:.3f}" for k, _, _ in TARGETS[args.table]) + " |")
    print(f"wrote {args.out} and {cache_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
