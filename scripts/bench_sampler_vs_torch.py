#!/usr/bin/python3
"""The C++ UniHM sampler against its PyTorch twin at paper size, in one run, same weights, same threads.

Writes a paper-size random-weight checkpoint (LFQ-VAE 128/1-2-4, backbone 9 x 512 / 16 heads / FFN 2048,
denoiser 5 x 512, 8192 codes, DDIM 20 steps, guidance 2.5 => cond + uncond batch of 2) with a CLIP-size text
tower (12 x 512, vocab 49408; a synthetic BPE merges file trained on a few captions stands in for CLIP's) or,
with --text builtin, the small built-in encoder. Then samples `--repeats` times (196 frames, greedy) with
unihm_eval.Sampler and with model/reference/unihm.py in eval mode under torch.no_grad, and prints the median
ms per sample with the breakdown (text, backbone, denoiser, decoder) and the ratio.
Threads: OMP_NUM_THREADS=n for the C++ (the script re-executes itself to set it before the import) and
torch.set_num_threads(n).
  /usr/bin/python3 scripts/bench_sampler_vs_torch.py --threads 2
  /usr/bin/python3 scripts/bench_sampler_vs_torch.py --threads 2 --half   (matrices stored as float16)
  /usr/bin/python3 scripts/bench_sampler_vs_torch.py --write-weights /tmp/paper.safetensors  (for bench_sampler)
"""
import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

CAPTIONS = ["a person walks forward, turns around and sits down on a chair", "a man jumps up and down twice",
            "someone picks up a box from the floor and carries it to the table", "a person waves with the left hand",
            "the person runs in a circle then stops", "a woman kicks with her right leg"]


def paper_config(text, bpe_path):
    if text == "clip":
        text_cfg = {"encoder": "clip", "bpe_path": bpe_path}  # ClipTextTower defaults: 12 x 512, vocab 49408
    else:
        text_cfg = {"encoder": "builtin", "width": 256, "layers": 4, "heads": 4, "ffn": 1024, "max_words": 32,
                    "out_dim": 512}
    return {"vae": {}, "text": text_cfg, "backbone": {}, "denoiser": {}, "sampler": {"guidance_scale": 2.5}}


def write_merges(path):
    from model.reference.bpe import train_merges
    merges = train_merges(CAPTIONS * 3, 400)
    pathlib.Path(path).write_text("#version: 0.2\n" + "".join(f"{a} {b}\n" for a, b in merges))


def write_weights(path, text, bpe_path, half=False):
    from model.reference.unihm import UniHM
    model = UniHM.from_config(paper_config(text, bpe_path), seed=0)
    if not half:
        model.export(str(path))
        return model
    from reference.safetensors_io import save_file
    import numpy as np
    tensors, meta = model.export_tensors()  # matrices as float16, as the trained checkpoints store them
    save_file({k: (v.astype(np.float16) if v.ndim >= 2 else v) for k, v in tensors.items()}, str(path), meta)
    return model


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--frames", type=int, default=196)
    ap.add_argument("--text", choices=["clip", "builtin"], default="clip")
    ap.add_argument("--weights", help="reuse this paper-size file (else a temporary one is written)")
    ap.add_argument("--bpe", help="merges file for a CLIP checkpoint (else a synthetic one is written)")
    ap.add_argument("--write-weights", metavar="FILE", help="only write a paper-size file (and FILE.bpe) and exit")
    ap.add_argument("--skip-torch", action="store_true", help="time the C++ sampler only")
    ap.add_argument("--half", action="store_true",
                    help="store the random matrices as float16 (both sides then compute with those values; the C++ "
                         "products read the 16-bit weights, half the bytes)")
    args = ap.parse_args()
    if os.environ.get("OMP_NUM_THREADS") != str(args.threads):
        os.environ["OMP_NUM_THREADS"] = str(args.threads)
        os.execv(sys.executable, [sys.executable] + sys.argv)

    import torch
    torch.set_num_threads(args.threads)
    if args.write_weights:
        bpe = args.write_weights + ".bpe"
        write_merges(bpe)
        write_weights(args.write_weights, args.text, bpe, args.half)
        print(f"wrote {args.write_weights} (text: {args.text}; merges {bpe})")
        return
    tmp = tempfile.mkdtemp(prefix="unihm_bench_sampler_") if not (args.bpe and args.weights) else None
    bpe = args.bpe or os.path.join(tmp, "merges.txt")
    if not args.bpe:
        write_merges(bpe)
    path = args.weights or os.path.join(tmp, "paper.safetensors")
    if not args.weights:
        t0 = time.perf_counter()
        write_weights(path, args.text, bpe, args.half)
        print(f"wrote a paper-size random-weight file ({os.path.getsize(path) / 2 ** 20:.0f} MiB, text: {args.text}) "
              f"in {time.perf_counter() - t0:.1f} s")
    build = pathlib.Path(os.environ.get("UNIHM_BUILD_DIR", ROOT / "build"))
    sys.path.insert(0, str(build / "python"))
    import unihm_eval as ue
    from model.reference.unihm import UniHM

    sampler = ue.Sampler(path, bpe)
    model = UniHM.from_file(path, bpe_path=bpe)
    keys = ("text", "backbone", "denoiser", "decoder")
    rows = {}

    def timed(name, fn):
        walls, parts = [], {k: [] for k in keys}
        fn(0)  # warm-up (page faults, caches)
        for i in range(args.repeats):
            t0 = time.perf_counter()
            stages = fn(i + 1)
            walls.append((time.perf_counter() - t0) * 1000)
            for k in keys:
                parts[k].append(stages[k])
        rows[name] = (statistics.median(walls), {k: statistics.median(v) for k, v in parts.items()})

    text = CAPTIONS[0]
    timed("C++ (unihm_eval.Sampler)",
          lambda s: sampler.sample(text, seed=s, frames=args.frames)["timing_ms"])
    if not args.skip_torch:
        def torch_once(s):
            tm = {}
            model.sample(text, frames=args.frames, seed=s, timing=tm)
            return tm
        timed("PyTorch twin (eval, no_grad)", torch_once)
    print(f"\n{args.frames} frames, guidance 2.5 (batch of 2), 20 DDIM steps, {args.threads} thread(s), "
          f"median of {args.repeats}:")
    print(f"{'':32s} {'total ms':>9s} " + " ".join(f"{k:>9s}" for k in keys))
    for name, (wall, parts) in rows.items():
        print(f"{name:32s} {wall:9.1f} " + " ".join(f"{parts[k]:9.1f}" for k in keys))
    if len(rows) == 2:
        (c, _), (t, _) = rows.values()
        print(f"speed-up C++ vs twin: {t / c:.1f}x")


if __name__ == "__main__":
    main()
