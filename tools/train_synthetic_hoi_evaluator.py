#!/usr/bin/env python3
"""Train the embedded evaluator of the synthetic Text-to-HOI and in-scene tables (demo Tables II and
III): the same networks, widths, crops and contrastive loss as tools/train_synthetic_evaluator.py,
trained on the HOI and scene TRAIN sequences (human joints at 30 fps -> 263-d features; objects and
scenes are scored by the physical metrics, not by the embedding).

    /usr/bin/python3 tools/train_synthetic_hoi_evaluator.py --build-dir build \
        --out evaluator/weights/synthetic_hoi_evaluator.safetensors

The sets come from `unihm-eval demo --export-only --export DIR` run by this script with the
benchmark seed and sizes below (the demo's defaults), so the test splits the demo scores are never
seen. Reproducible: one --seed drives data order, crops and initialisation (torch on CPU, fixed
thread count).
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build-dir", default="build", help="where the unihm_eval module (python/) and unihm-eval are")
    p.add_argument("--cli", default=None, help="unihm-eval executable (default: BUILD_DIR/unihm-eval)")
    p.add_argument("--out", default=str(ROOT / "evaluator/weights/synthetic_hoi_evaluator.safetensors"))
    p.add_argument("--hoi-train", type=int, default=600)
    p.add_argument("--scene-train", type=int, default=300)
    p.add_argument("--benchmark-seed", type=int, default=2024, help="the demo's generator seed")
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--width", type=int, default=128, help="hidden and embedding width")
    p.add_argument("--word-dim", type=int, default=64)
    p.add_argument("--margin", type=float, default=10.0)
    return p.parse_args()


def export_train_sets(build, args, where):
    subprocess.run([args.cli or str(build / "unihm-eval"), "demo", "--export-only", "--export", str(where), "--train", "40",
                    "--test", "40", "--hoi-train", str(args.hoi_train), "--hoi-test", "40", "--scene-train",
                    str(args.scene_train), "--scene-test", "40", "--benchmark-seed", str(args.benchmark_seed)],
                   check=True)


def main():
    args = parse_args()
    build = pathlib.Path(args.build_dir).resolve()
    sys.path.insert(0, str(build / "python"))
    sys.path.insert(0, str(ROOT / "tests"))
    import numpy as np
    import torch
    import unihm_eval as u
    from reference import t2m_evaluator_torch as twin
    from reference import safetensors_io

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)

    with tempfile.TemporaryDirectory() as tmp:
        export_train_sets(build, args, tmp)
        sets = [np.load(f"{tmp}/{part}/train.npz") for part in ("hoi", "scene")]
        joints = [s["joints"][i, :s["lengths"][i]] for s in sets for i in range(len(s["lengths"]))]
        texts = [list(t) for s in sets for t in s["texts"]]
    train_feats = [u.features_from_joints(j) for j in joints]
    frames = np.concatenate(train_feats)
    mean = frames.mean(0).astype(np.float32)
    std = np.maximum(frames.std(0), 1e-2).astype(np.float32)  # floor: near-constant dims (contacts, padding)

    vocab = u.synthetic_vocabulary(texts)
    onehot = u.WordVectorizer(np.eye(len(vocab), dtype=np.float32), vocab)

    def encode(captions):
        w, pos, lens = onehot.encode([u.tag_synthetic_caption(c) for c in captions])
        return torch.from_numpy(np.argmax(w, axis=2)), torch.from_numpy(pos), torch.from_numpy(np.asarray(lens))

    movement, motion, text = twin.make_networks(
        feature_dim=frames.shape[1], movement_hidden=args.width, movement_latent=args.width,
        motion_hidden=args.width, word_dim=args.word_dim, text_hidden=args.width, embedding_dim=args.width,
        seed=args.seed)
    words = torch.nn.Embedding(len(vocab), args.word_dim)
    params = [p for m in (movement, motion, text, words) for p in m.parameters()]
    opt = torch.optim.Adam(params, lr=1e-3)

    def crop_batch(idx, padded=196):
        """Guo et al.'s evaluation crop (multiple of 4, one unit shorter with probability 1/3)."""
        lengths = np.empty(len(idx), np.int64)
        batch = np.zeros((len(idx), padded, frames.shape[1]), np.float32)
        for b, i in enumerate(idx):
            f = (train_feats[i] - mean) / std
            n = 4 * (len(f) // 4)
            if rng.random() < 1 / 3 and n - 4 >= 4:
                n -= 4
            a = rng.integers(0, len(f) - n + 1)
            batch[b, :n] = f[a:a + n]
            lengths[b] = n
        return batch, lengths

    n = len(train_feats)
    t0 = time.time()
    for epoch in range(args.epochs):
        for m in (movement, motion, text):
            m.train(True)
        perm = rng.permutation(n)
        total = 0.0
        for s in range(0, n - args.batch_size + 1, args.batch_size):
            idx = perm[s:s + args.batch_size]
            batch, lengths = crop_batch(idx)
            captions = [texts[i][rng.integers(0, len(texts[i]))] for i in idx]
            order = np.argsort(-lengths, kind="stable")
            m_emb = motion(movement(torch.from_numpy(batch[order])[..., :-4]), torch.from_numpy(lengths[order] // 4))
            ids, pos, lens = encode([captions[i] for i in order])
            t_order = torch.argsort(-lens, stable=True)
            t_emb = text(words(ids[t_order]), pos[t_order], lens[t_order])[torch.argsort(t_order)]
            pos_d = (t_emb - m_emb).norm(dim=1)
            neg_d = (t_emb - m_emb.roll(int(rng.integers(1, len(idx))), 0)).norm(dim=1)
            loss = (pos_d ** 2).mean() + (torch.clamp(args.margin - neg_d, min=0) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, 1.0)
            opt.step()
            total += loss.item() * len(idx)
        print(f"epoch {epoch + 1}/{args.epochs} loss {total / n:.4f} ({time.time() - t0:.0f} s)", flush=True)

    for m in (movement, motion, text):
        m.eval()
    metadata = {"format": "unihm t2m evaluator", "trained_by": "tools/train_synthetic_hoi_evaluator.py",
                "benchmark_seed": str(args.benchmark_seed), "hoi_train": str(args.hoi_train),
                "scene_train": str(args.scene_train), "seed": str(args.seed), "epochs": str(args.epochs),
                "text_vocab.words": json.dumps(vocab)}
    tensors = twin.state_tensors(movement, motion, text)
    tensors["meta.mean"], tensors["meta.std"] = mean, std
    tensors["text_vocab.vectors"] = words.weight.detach().numpy().astype(np.float32)
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    safetensors_io.save_file(tensors, args.out, metadata)
    print(f"wrote {args.out} ({pathlib.Path(args.out).stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
