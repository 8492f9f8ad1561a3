"""numpy/scipy implementation of the text-to-motion metrics, written from docs/protocol.md 1.1-1.6.

This is the parity oracle for unihm_eval: it performs the same numpy/scipy operations, in the same
order and dtypes, as the community's evaluation scripts (Guo et al. and its copies), but it was
written from the published definitions, not copied. Every function works on numpy arrays and uses
numpy's global legacy RNG where the scripts do.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg


# ---------------------------------------------------------------- 1.1 FID
def calculate_activation_statistics(activations: np.ndarray):
    """mu: np.mean over rows (float32 stays float32); sigma: np.cov, rows are observations."""
    mu = np.mean(activations, axis=0)
    sigma = np.cov(activations, rowvar=False)
    return mu, sigma


class ImaginaryComponentError(ValueError):
    """What the reference raises when sqrtm's diagonal has an imaginary part above 1e-3."""


def calculate_frechet_distance(mu1, sigma1, mu2, sigma2, eps=1e-6):
    """|mu1 - mu2|^2 + tr(S1) + tr(S2) - 2 tr(sqrtm(S1 S2)) with scipy's sqrtm of the product.

    NaN/inf inputs raise (asarray_chkfinite). A non-finite sqrtm is retried with eps on both
    diagonals (the traces keep the original matrices). A complex result whose diagonal has an
    imaginary part above 1e-3 raises ImaginaryComponentError; otherwise the real part is used.
    """
    mu1 = np.atleast_1d(mu1)
    mu2 = np.atleast_1d(mu2)
    sigma1 = np.atleast_2d(sigma1)
    sigma2 = np.atleast_2d(sigma2)
    if mu1.shape != mu2.shape or sigma1.shape != sigma2.shape:
        raise ValueError("mean vectors / covariances have different shapes")
    for a in (mu1, mu2, sigma1, sigma2):
        np.asarray_chkfinite(a)
    diff = mu1 - mu2
    covmean, _ = scipy.linalg.sqrtm(sigma1.dot(sigma2), disp=False)
    if not np.isfinite(covmean).all():
        offset = np.eye(sigma1.shape[0]) * eps
        covmean = scipy.linalg.sqrtm((sigma1 + offset).dot(sigma2 + offset))
    if np.iscomplexobj(covmean):
        if not np.allclose(np.diagonal(covmean).imag, 0, atol=1e-3):
            raise ImaginaryComponentError("Imaginary component {}".format(np.max(np.abs(covmean.imag))))
        covmean = covmean.real
    tr_covmean = np.trace(covmean)
    return diff.dot(diff) + np.trace(sigma1) + np.trace(sigma2) - 2 * tr_covmean


def fid(act_gt, act_gen):
    mu1, s1 = calculate_activation_statistics(act_gt)
    mu2, s2 = calculate_activation_statistics(act_gen)
    return calculate_frechet_distance(mu1, s1, mu2, s2)


def frechet_distance_eigh(mu1, sigma1, mu2, sigma2):
    """float64 symmetric-eigen route, an accurate value where scipy's sqrtm is unstable."""
    diff = (mu1 - mu2).astype(np.float32)
    w, v = np.linalg.eigh(sigma1)
    w = np.clip(w, 0, None)
    half = (v * np.sqrt(w)) @ v.T
    m = half @ sigma2 @ half
    lam = np.linalg.eigvalsh((m + m.T) / 2)
    tr_covmean = np.sqrt(np.clip(lam, 0, None)).sum()
    return float(diff.dot(diff)) + np.trace(sigma1) + np.trace(sigma2) - 2 * tr_covmean


# ---------------------------------------------------------------- 1.3 / 1.4 retrieval
def euclidean_distance_matrix(matrix1, matrix2):
    """Expanded float32 distances sqrt(|a|^2 + |b|^2 - 2 a.b), no clamp (NaN possible)."""
    d1 = -2 * np.dot(matrix1, matrix2.T)
    d2 = np.sum(np.square(matrix1), axis=1, keepdims=True)
    d3 = np.sum(np.square(matrix2), axis=1)
    return np.sqrt(d1 + d2 + d3)


def calculate_top_k(argsorted, top_k):
    """Boolean (rows, top_k): is the true column among the first k of the argsorted row."""
    size = argsorted.shape[0]
    truth = np.expand_dims(np.arange(size), 1).repeat(size, 1)
    bool_mat = argsorted == truth
    correct = np.zeros(size, dtype=bool)
    columns = []
    for k in range(top_k):
        correct = correct | bool_mat[:, k]
        columns.append(correct[:, None])
    return np.concatenate(columns, axis=1)


def r_precision_and_matching(text_emb, motion_emb, batch_size=32, top_k=3, nan_to_zero=False):
    """Consecutive batches of batch_size, last partial batch dropped, hits pooled over rows.

    The matching score accumulates the per-batch float32 traces as the scripts do (a float32 sum
    across batches).
    """
    n_batches = text_emb.shape[0] // batch_size
    top_k_count = np.zeros(top_k)
    matching_sum = 0
    for b in range(n_batches):
        t = text_emb[b * batch_size:(b + 1) * batch_size]
        m = motion_emb[b * batch_size:(b + 1) * batch_size]
        dist = euclidean_distance_matrix(t, m)
        if nan_to_zero:
            dist = np.nan_to_num(dist)
        matching_sum += dist.trace()
        argsorted = np.argsort(dist, axis=1)
        top_k_count += calculate_top_k(argsorted, top_k).sum(axis=0)
    rows = n_batches * batch_size
    return top_k_count / rows, matching_sum / rows


def r_precision_shuffled(text_emb, motion_emb, permutation, batch_size=32, top_k=3):
    """MLD/MotionGPT: reorder all rows by the permutation, batch, NaN distances -> 0."""
    permutation = np.asarray(permutation)
    return r_precision_and_matching(text_emb[permutation], motion_emb[permutation], batch_size, top_k,
                                    nan_to_zero=True)


# ---------------------------------------------------------------- 1.2 / 1.5 diversity, multimodality
def calculate_diversity(activation, diversity_times):
    """Two draws from numpy's global RNG, then the mean L2 distance of the pairs."""
    assert activation.ndim == 2
    assert activation.shape[0] > diversity_times
    n = activation.shape[0]
    first = np.random.choice(n, diversity_times, replace=False)
    second = np.random.choice(n, diversity_times, replace=False)
    dist = scipy.linalg.norm(activation[first] - activation[second], axis=1)
    return dist.mean()


def calculate_multimodality(activation, multimodality_times):
    """activation (S, R, D); index pairs out of R shared by all S texts."""
    assert activation.ndim == 3
    assert activation.shape[1] > multimodality_times
    r = activation.shape[1]
    first = np.random.choice(r, multimodality_times, replace=False)
    second = np.random.choice(r, multimodality_times, replace=False)
    dist = scipy.linalg.norm(activation[:, first] - activation[:, second], axis=2)
    return dist.mean()


def diversity_indices(n, times, seed):
    """The index pairs calculate_diversity draws right after np.random.seed(seed)."""
    np.random.seed(seed)
    first = np.random.choice(n, times, replace=False)
    second = np.random.choice(n, times, replace=False)
    return first, second


# ---------------------------------------------------------------- 1.6 replications
def get_metric_statistics(values, replication_times=None):
    """(mean, 1.96 * population std / sqrt(n)) along axis 0."""
    values = np.asarray(values)
    n = values.shape[0] if replication_times is None else replication_times
    mean = np.mean(values, axis=0)
    std = np.std(values, axis=0)
    return mean, 1.96 * std / np.sqrt(n)
