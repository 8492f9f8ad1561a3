#!/usr/bin/env python3
"""Train the embedded text-motion evaluator of the synthetic benchmark (Guo et al.'s architecture at
smaller widths, contrastive training) and write it as a safetensors file unihm-eval loads.

    /usr/bin/python3 tools/train_synthetic_evaluator.py --build-dir build \
        --out evaluator/weights/synthetic_t2m_evaluator.safetensors

Reproducible: one --seed drives the data order, crops and initialisation (torch on CPU, fixed thread
count). Only the TRAIN split is used for training and for the normalisation statistics; the test split
the demo scores is drawn from disjoint generator seeds and is only scored at the end, for the record.
The networks are tests/reference/t2m_evaluator_torch.py (the PyTorch twin used for parity); word vectors
are learned with them and stored in the file (text_vocab.vectors, words in the metadata).
"""
import argparse
import json
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build-dir", default="build")
    p.add_argument("--out", default=str(ROOT / "evaluator/weights/synthetic_t2m_evaluator.safetensors"))
    p.add_argument("--train-motions", type=int, default=6144)
    p.add_argument("--benchmark-seed", type=int, default=2024, help="the demo's generator seed")
    p.add_argument("--epochs", type=int, default=24)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--width", type=int, default=128, help="hidden and embedding width")
    p.add_argument("--word-dim", type=int, default=64)
    p.add_argument("--margin", type=float, default=10.0)
    return p.parse_args()


def main():
    args = parse_args()
    build = pathlib.Path(args.build_dir).resolve()
    sys.path.insert(0, str(build / "python"))
    sys.path.insert(0, str(ROOT / "tests"))
    import numpy as np
    import torch
    import unihm_eval as u
    from reference import t2m_evaluator_torch as twin

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)

    bench = u.make_synthetic_benchmark(train_motions=args.train_motions, test_motions=1024, seed=args.benchmark_seed)
    train, test = bench["train"], bench["test"]

    def features_of(s):
        return [u.features_from_joints(s["joints"][i, :s["lengths"][i]]) for i in range(len(s["lengths"]))]

    train_feats = features_of(train)
    frames = np.concatenate(train_feats)
    mean = frames.mean(0).astype(np.float32)
    std = np.maximum(frames.std(0), 1e-2).astype(np.float32)  # floor: near-constant dims (contacts, padding)

    vocab = u.synthetic_vocabulary([list(t) for t in train["texts"]])
    onehot = u.WordVectorizer(np.eye(len(vocab), dtype=np.float32), vocab)  # encodes rows as one-hots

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

    def crop_batch(feats, idx, padded=196):
        """Guo et al.'s evaluation crop (multiple of 4, one unit shorter with probability 1/3)."""
        lengths = np.empty(len(idx), np.int64)
        batch = np.zeros((len(idx), padded, frames.shape[1]), np.float32)
        for b, i in enumerate(idx):
            f = (feats[i] - mean) / std
            n = 4 * (len(f) // 4)
            if rng.random() < 1 / 3 and n - 4 >= 4:
                n -= 4
            a = rng.integers(0, len(f) - n + 1)
            batch[b, :n] = f[a:a + n]
            lengths[b] = n
        return batch, lengths

    def embed(batch, lengths, captions, train_mode):
        for m in (movement, motion, text):
            m.train(train_mode)
        order = np.argsort(-lengths, kind="stable")
        mov = movement(torch.from_numpy(batch[order])[..., :-4])
        m_emb = motion(mov, torch.from_numpy(lengths[order] // 4))
        ids, pos, lens = encode([captions[i] for i in order])
        t_order = torch.argsort(-lens, stable=True)
        t_emb = text(words(ids[t_order]), pos[t_order], lens[t_order])
        t_emb = t_emb[torch.argsort(t_order)]
        return t_emb, m_emb  # both in `order`

    n = len(train_feats)
    t0 = time.time()
    for epoch in range(args.epochs):
        perm = rng.permutation(n)
        total = 0.0
        for s in range(0, n - args.batch_size + 1, args.batch_size):
            idx = perm[s:s + args.batch_size]
            batch, lengths = crop_batch(train_feats, idx)
            captions = [train["texts"][i][rng.integers(0, train["texts"].shape[1])] for i in idx]
            t_emb, m_emb = embed(batch, lengths, captions, True)
            pos_d = (t_emb - m_emb).norm(dim=1)
            shift = int(rng.integers(1, len(idx)))
            neg_d = (t_emb - m_emb.roll(shift, 0)).norm(dim=1)
            loss = (pos_d ** 2).mean() + (torch.clamp(args.margin - neg_d, min=0) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, 1.0)
            opt.step()
            total += loss.item() * len(idx)
        print(f"epoch {epoch + 1}/{args.epochs} loss {total / n:.4f} ({time.time() - t0:.0f} s)", flush=True)

    for m in (movement, motion, text):
        m.eval()
    metadata = {"format": "unihm t2m evaluator", "trained_by": "tools/train_synthetic_evaluator.py",
                "benchmark_seed": str(args.benchmark_seed), "train_motions": str(args.train_motions),
                "seed": str(args.seed), "epochs": str(args.epochs), "text_vocab.words": json.dumps(vocab)}
    tensors = twin.state_tensors(movement, motion, text)
    tensors["meta.mean"], tensors["meta.std"] = mean, std
    tensors["text_vocab.vectors"] = words.weight.detach().numpy().astype(np.float32)
    from reference import safetensors_io
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    safetensors_io.save_file(tensors, args.out, metadata)
    print(f"wrote {args.out} ({pathlib.Path(args.out).stat().st_size / 1e6:.2f} MB)")

    # For the record only: R-precision of the test split through the C++ evaluator.
    ev = u.T2MEvaluator(args.out)
    test_feats = features_of(test)
    batch, lengths = crop_batch(test_feats, np.arange(len(test_feats)))
    m_emb = ev.motion_embeddings(batch, lengths)
    vec = u.WordVectorizer(tensors["text_vocab.vectors"], vocab)
    w, pos, lens = vec.encode([u.tag_synthetic_caption(t[0]) for t in test["texts"]])
    t_emb = ev.text_embeddings(w, pos, lens)
    print("test R-precision top-1/2/3:", u.r_precision(t_emb, m_emb), "matching score:", u.matching_score(t_emb, m_emb))


if __name__ == "__main__":
    main()
