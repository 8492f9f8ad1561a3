#!/usr/bin/env python3
"""unihm-eval's Guo et al. evaluator against the PyTorch twin, same weights (paper size, random), same
thread count, one run:

1. motion-encoder throughput on --motions motions (lengths 40..196, multiples of 4) at the reference
   batch size (32), with the FLOP rate and its fraction of this machine's Eigen SGEMM rate
   (measured by build/unihm_bench --benchmark_filter=Sgemm, times the thread count);
2. the whole replication protocol (--replications, default 20; synthetic motions, ground truth against
   a noisy copy) through `unihm_eval.score` against tests/reference/protocol.py driving the twin
   (PyTorch + numpy doing the same work: features, crops, embeddings, metrics).

    /usr/bin/python3 scripts/bench_evaluator_vs_torch.py --build-dir build --threads 2

Long: the PyTorch side of part 2 takes about 5 minutes per replication at 4640 motions on 2 cores;
--protocol-motions and --replications scale it down (the README says what was run).
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build-dir", default="build")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--motions", type=int, default=4640)
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--protocol-motions", type=int, default=4640)
    p.add_argument("--replications", type=int, default=20)
    p.add_argument("--skip-protocol", action="store_true")
    p.add_argument("--skip-encoder", action="store_true")
    return p.parse_args()


def motion_flops(length):
    """Multiply-adds x 2 of one motion through the paper-size motion side (what the GRU consumes)."""
    s = length // 4
    conv1 = (2 * s + 1) * 2 * 259 * 4 * 512
    conv2 = s * 2 * 512 * 4 * 512
    linear = s * 2 * (512 * 512 + 512 * 1024)
    gru = s * 2 * 2 * (1024 * 3072 * 2)  # input and hidden projections, two directions
    head = 2 * (2048 * 1024 + 1024 * 512)
    return conv1 + conv2 + linear + gru + head


def sgemm_rate(build):
    out = subprocess.run([str(build / "unihm_bench"), "--benchmark_filter=Sgemm", "--benchmark_format=json",
                          "--benchmark_min_time=0.5"], capture_output=True, text=True, check=True).stdout
    return json.loads(out)["benchmarks"][0]["FLOPS"]


def main():
    args = parse_args()
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.threads)
    build = pathlib.Path(args.build_dir).resolve()
    sys.path.insert(0, str(build / "python"))
    sys.path.insert(0, str(ROOT / "tests"))
    import numpy as np
    import torch
    import unihm_eval as u
    from reference import protocol, safetensors_io
    from reference import t2m_evaluator_torch as twin

    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    movement, motion, text = twin.make_networks(seed=1)
    mean = rng.normal(0, 0.1, 263).astype(np.float32)
    std = rng.uniform(0.5, 2.0, 263).astype(np.float32)
    bench = u.make_synthetic_benchmark(train_motions=16, test_motions=args.protocol_motions, seed=3)
    words = u.synthetic_vocabulary([list(t) for t in bench["test"]["texts"]])
    vectors = rng.normal(0, 1, (len(words), 300)).astype(np.float32)
    tensors = twin.state_tensors(movement, motion, text)
    tensors.update({"meta.mean": mean, "meta.std": std, "text_vocab.vectors": vectors})
    weights = pathlib.Path(tempfile.mkdtemp()) / "paper_size_random.safetensors"
    safetensors_io.save_file(tensors, str(weights), {"text_vocab.words": json.dumps(words)})
    ev = u.T2MEvaluator(str(weights))
    print(f"threads={args.threads} torch {torch.__version__} (threads {torch.get_num_threads()}) "
          f"numpy {np.__version__} unihm_eval {u.__version__}")

    if not args.skip_encoder:
        encoder_throughput(args, build, np, twin, ev, movement, motion, rng)
    if args.skip_protocol:
        return
    protocol_side_by_side(args, np, u, protocol, twin, weights, movement, motion, text, mean, std, vectors, words,
                          bench, rng)


def encoder_throughput(args, build, np, twin, ev, movement, motion, rng):
    lengths = rng.integers(10, 50, args.motions) * 4
    x = rng.normal(0, 1, (args.motions, 196, 263)).astype(np.float32)
    batches = [slice(i, i + args.batch) for i in range(0, args.motions, args.batch)]
    t0 = time.perf_counter()
    for b in batches:
        twin.motion_embeddings(movement, motion, x[b], lengths[b])
    t_torch = time.perf_counter() - t0
    t0 = time.perf_counter()
    for b in batches:
        ev.motion_embeddings(x[b], lengths[b])
    t_ours = time.perf_counter() - t0
    flops = sum(motion_flops(int(n)) for n in lengths)
    machine = sgemm_rate(build) * args.threads
    print(f"motion encoder, {args.motions} motions, batch {args.batch}:")
    print(f"  PyTorch    {args.motions / t_torch:8.1f} motions/s  {flops / t_torch / 1e9:6.1f} GFLOP/s")
    print(f"  unihm-eval {args.motions / t_ours:8.1f} motions/s  {flops / t_ours / 1e9:6.1f} GFLOP/s "
          f"= {flops / t_ours / machine:.0%} of Eigen SGEMM x {args.threads} threads "
          f"({machine / 1e9:.0f} GFLOP/s)")
    print(f"  ratio {t_torch / t_ours:.1f}x")


def protocol_side_by_side(args, np, u, protocol, twin, weights, movement, motion, text, mean, std, vectors, words,
                          bench, rng):
    test = bench["test"]
    noisy = dict(test, joints=(test["joints"] + rng.normal(0, 0.01, test["joints"].shape)).astype(np.float32))
    t0 = time.perf_counter()
    u.score(test, [noisy], features=str(weights), replications=args.replications, seed=0)
    t_ours = time.perf_counter() - t0
    fx = protocol.LearnedTwin(movement, motion, text, mean, std, vectors, words, u.tag_synthetic_caption)
    t0 = time.perf_counter()
    protocol.score(test, [("noisy", noisy, None)], replications=args.replications, seed=0, extractor=fx)
    t_ref = time.perf_counter() - t0
    print(f"protocol, {args.replications} replications, {args.protocol_motions} motions (ground truth vs noisy):")
    print(f"  PyTorch + numpy {t_ref:8.1f} s   unihm-eval {t_ours:7.1f} s   ratio {t_ref / t_ours:.1f}x")


if __name__ == "__main__":
    main()
