"""numpy/scipy implementation of unihm-eval's replication protocol with weight-free features.

Written from the definitions (PROTOCOL.md 1.6-1.7 and README "Random streams"), independently of the
C++ code: counter-based crop stream, Guo et al.'s crop rule, features standardised by the ground
truth, FID through scipy's sqrtm, diversity then multimodality pairs from numpy's legacy global RNG
seeded once. Used as the parity oracle of `unihm_eval.score` and as the Python peer in the benchmark.
"""
from __future__ import annotations

import numpy as np

from reference import motion_features as mf
from reference import t2m_metrics as t2m

_M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def _mix(z):
    """splitmix64's finaliser on uint64 arrays (arithmetic wraps modulo 2**64)."""
    with np.errstate(over="ignore"):
        z = z + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def stream_bits(seed, consumer, replication, pass_, items, draw):
    h = _mix(np.full(len(items), seed, dtype=np.uint64))
    for part in (consumer, replication, pass_):
        h = _mix(h ^ np.uint64(part))
    h = _mix(h ^ np.asarray(items, dtype=np.uint64))
    return _mix(h ^ np.uint64(draw))


def below(bits, n):
    """floor(bits * n / 2**64) for n < 2**32, without 128-bit integers."""
    n = np.asarray(n, dtype=np.uint64)
    hi, lo = bits >> np.uint64(32), bits & np.uint64(0xFFFFFFFF)
    return (hi * n + ((lo * n) >> np.uint64(32))) >> np.uint64(32)


CROPS = 1


def draw_crops(lengths, seed, replication, pass_, unit=4, min_frames=3):
    items = np.arange(len(lengths))
    length = unit * (lengths // unit)
    shorter = below(stream_bits(seed, CROPS, replication, pass_, items, 0), 3) == 0
    length = np.where(shorter & (length - unit >= min_frames), length - unit, length)
    start = below(stream_bits(seed, CROPS, replication, pass_, items, 1), lengths - length + 1)
    return start.astype(np.int64), length.astype(np.int64)


class WeightFree:
    """Features of each crop, standardised by the ground truth's whole-motion mean and std."""

    def __init__(self, kind, gt):
        raw = self.raw(gt, np.zeros(len(gt["lengths"]), np.int64), gt["lengths"])
        f = raw.astype(np.float64)
        var = f.var(axis=0)
        self.mean = f.mean(axis=0).astype(np.float32)
        self.inv_std = np.where(var > 1e-12, 1.0 / np.sqrt(var), 1.0).astype(np.float32)
        self.kind = kind

    kind = "kinetic"

    def raw(self, s, start, length):
        return np.stack([mf.motion_features(s["joints"][i, a:a + n], s["fps"], self.kind)
                         for i, (a, n) in enumerate(zip(start, length))]).astype(np.float32)

    def embed(self, s, start, length):
        return (self.raw(s, start, length) - self.mean) * self.inv_std


def _diversity_times(n, requested=300):
    return requested if n > requested else (100 if n > 100 else 0)


def _grouped(mm, emb):
    """(S, R, D) from a multimodality set's 'group' key: groups ascending, members in order."""
    groups = mm["group"]
    order = np.concatenate([np.flatnonzero(groups == g) for g in np.unique(groups)])
    s = len(np.unique(groups))
    return emb[order].reshape(s, len(order) // s, emb.shape[1])


def score(gt, models, kind="kinetic", replications=20, seed=0, mm_times=10):
    """models: list of (label, set, mm_set or None); sets are dicts as unihm_eval.load_motion_set returns.
    Returns {label: {metric: (values, mean, ci95)}} with the ground-truth row first."""
    fx = WeightFree.__new__(WeightFree)
    fx.kind = kind
    WeightFree.__init__(fx, kind, gt)
    rows = [("ground truth", gt, None)] + list(models)
    values = {label: {} for label, _, _ in rows}

    def embed(s, rep, pass_):
        start, length = draw_crops(s["lengths"], seed, rep, pass_)
        return fx.embed(s, start, length)

    np.random.seed(seed)
    for rep in range(replications):
        ref_mu, ref_sigma = t2m.calculate_activation_statistics(embed(gt, rep, 0))
        embeddings = []
        for k, (label, s, _) in enumerate(rows):
            emb = embed(s, rep, 1 + 2 * k)
            embeddings.append(emb)
            mu, sigma = t2m.calculate_activation_statistics(emb)
            values[label].setdefault("fid", []).append(t2m.calculate_frechet_distance(ref_mu, ref_sigma, mu, sigma))
        for (label, s, _), emb in zip(rows, embeddings):
            times = _diversity_times(len(emb))
            if times:
                values[label].setdefault("diversity", []).append(t2m.calculate_diversity(emb, times))
        for k, (label, _, mm) in enumerate(rows):
            if mm is not None:
                grouped = _grouped(mm, embed(mm, rep, 2 + 2 * k))
                values[label].setdefault("multimodality", []).append(t2m.calculate_multimodality(grouped, mm_times))
    out = {}
    for label, metrics in values.items():
        out[label] = {}
        for name, v in metrics.items():
            mean, ci = t2m.get_metric_statistics(np.asarray(v, dtype=np.float64))
            out[label][name] = (v, float(mean), float(ci))
    return out
