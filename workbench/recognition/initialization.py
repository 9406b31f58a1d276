"""The data-driven starting point of Baum-Welch for Gaussian-mixture HMMs.

State i takes the i-th equal slice of every sequence in time, and its mixture
components split those frames along their main axis (a few k-means steps).
"""

from __future__ import annotations

import numpy as np

from workbench.recognition.emissions import floor_covariances

__all__ = ["initial_chain", "initial_mixtures", "kmeans"]


def initial_chain(n_states: int, topology: str, mean_length: float):
    """startprob (S,) and transmat (S, S): a stay probability from the mean
    sequence length; "left-right" starts in state 0 and only moves forward."""
    S = n_states
    stay = float(np.clip(1.0 - S / max(mean_length, 1.0), 0.5, 0.95))
    if topology == "ergodic":
        startprob = np.full(S, 1.0 / S)
        transmat = np.full((S, S), (1.0 - stay) / max(S - 1, 1))
        np.fill_diagonal(transmat, stay if S > 1 else 1.0)
    else:
        startprob = np.eye(S)[0]
        transmat = np.diag(np.full(S, stay)) + np.diag(np.full(S - 1, 1.0 - stay), 1)
        transmat[-1, -1] = 1.0
    return startprob, transmat


def initial_mixtures(batches, n_states: int, n_mix: int, covariance_type: str,
                     min_covar: float, rng):
    """means (S, M, d) and floored covariances from time slices of ``batches``
    (a list of (N_k, T_k, d) arrays)."""
    S, M = n_states, n_mix
    d = batches[0].shape[2]
    slices = [[] for _ in range(S)]
    for batch in batches:
        T = batch.shape[1]
        edges = np.linspace(0, T, S + 1).round().astype(int)
        for state in range(S):
            lo, hi = edges[state], max(edges[state + 1], edges[state] + 1)
            slices[state].append(batch[:, min(lo, T - 1):min(hi, T)].reshape(-1, d))
    all_frames = np.concatenate([frames for group in slices for frames in group])
    overall_var = np.maximum(all_frames.var(axis=0), min_covar)
    full = covariance_type == "full"
    means = np.empty((S, M, d))
    covars = np.empty((S, M, d, d)) if full else np.empty((S, M, d))
    for state in range(S):
        frames = np.concatenate(slices[state])
        centres, labels = kmeans(frames, M, rng)
        means[state] = centres
        for component in range(M):
            members = frames[labels == component]
            if members.shape[0] < 2:
                members = frames
            if full:
                covars[state, component] = (np.atleast_2d(np.cov(members.T, bias=True))
                                            if members.shape[0] > 1 else np.diag(overall_var))
            else:
                covars[state, component] = members.var(axis=0)
    return means, floor_covariances(covars, min_covar, covariance_type)


def kmeans(frames, n_clusters, rng, n_steps: int = 8):
    """A small deterministic k-means: centres start at quantiles along the
    frames' main axis, then a few Lloyd steps.

    Parameters
    ----------
    frames : array, shape (F, d)

    Returns
    -------
    centres : array, shape (n_clusters, d)
    labels : array of int, shape (F,)
    """
    mean = frames.mean(axis=0)
    if n_clusters == 1:
        # What the Lloyd steps below converge to at once.
        return mean[None].copy(), np.zeros(frames.shape[0], dtype=np.int64)
    centred = frames - mean
    if centred.shape[0] > 1 and np.any(centred):
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        projection = centred @ vt[0]
    else:
        projection = np.zeros(frames.shape[0])
    order = np.argsort(projection, kind="stable")
    groups = np.array_split(order, n_clusters)
    centres = np.stack([frames[g].mean(axis=0) if g.size else mean for g in groups])
    spread = frames.std(axis=0)
    # Identical frames give identical centres; a tiny seeded jitter keeps the
    # components apart so EM can still separate them if the data allow it.
    centres = centres + rng.normal(scale=1e-6, size=centres.shape) * np.maximum(spread, 1e-3)
    labels = np.zeros(frames.shape[0], dtype=np.int64)
    for _ in range(n_steps):
        distances = ((frames[:, None, :] - centres[None]) ** 2).sum(axis=2)
        labels = np.argmin(distances, axis=1)
        counts = np.bincount(labels, minlength=n_clusters)
        sums = np.zeros_like(centres)
        np.add.at(sums, labels, frames)
        centres = np.where(counts[:, None] > 0, sums / np.maximum(counts, 1)[:, None], centres)
    return centres, labels
