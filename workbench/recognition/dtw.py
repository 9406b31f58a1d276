"""The baseline: 1-nearest-neighbor dynamic time warping with a Sakoe-Chiba band.

Every accuracy the workbench reports is shown next to this one, computed on the
same gestures (the published UCR numbers for the Wii Remote sets are 1-NN DTW).

Batching: after resampling every gesture has the same length T, so the dynamic
program runs once over the 2T - 1 anti-diagonals of the cost matrices of many
(query, reference) pairs at once; the cells of one anti-diagonal depend only on
the two before it. Why this is written here rather than taken from a library:
docs/design.md.

Recurrence (squared Euclidean local cost, distance = sqrt of the total)::

    D[0, 0] = 0,   D[i, j] = c(q_i, r_j) + min(D[i-1, j], D[i, j-1], D[i-1, j-1])
    for |i - j| <= w (the band), D = inf outside it.

Glossary (shapes)
-----------------
Q queries, N references, T frames (equal after resampling), d features.
"""

from __future__ import annotations

import numpy as np

from workbench.checks import NotFittedError
from workbench.recognition.features import resample_many

__all__ = ["dtw_distances", "DTWClassifier", "band_width"]


def band_width(n_frames: int, window: float | int) -> int:
    """The band half-width w in frames: a fraction of T (float < 1) or frames (int)."""
    if isinstance(window, (int, np.integer)) and not isinstance(window, bool):
        width = int(window)
    else:
        window = float(window)
        if not 0.0 <= window <= 1.0:
            raise ValueError(f"window as a fraction must be in [0, 1], got {window}")
        width = int(np.ceil(window * n_frames))
    if width < 0:
        raise ValueError(f"window must be >= 0, got {window}")
    return min(width, n_frames - 1)


def dtw_distances(queries, references, window: float | int = 0.1, *,
                  chunk_cells: int = 4_000_000) -> np.ndarray:
    """DTW distances between every query and every reference.

    Parameters
    ----------
    queries : array, shape (Q, T, d)
    references : array, shape (N, T, d)
    window : float or int
        Sakoe-Chiba band: a fraction of T, or a number of frames.
    chunk_cells : int
        Upper bound on the cost-matrix cells held at once (memory).

    Returns
    -------
    array, shape (Q, N)
    """
    queries = np.asarray(queries, dtype=np.float64)
    references = np.asarray(references, dtype=np.float64)
    if queries.ndim != 3 or references.ndim != 3 or queries.shape[1:] != references.shape[1:]:
        raise ValueError(f"queries (Q, T, d) and references (N, T, d) must share T and d, "
                         f"got {queries.shape} and {references.shape}")
    Q, T, _ = queries.shape
    N = references.shape[0]
    w = band_width(T, window)
    out = np.empty((Q, N))
    # Anti-diagonal k = i + j (1-based cells), cells with |i - j| <= w.
    diagonals = []
    for k in range(2, 2 * T + 1):
        i = np.arange(max(1, k - T), min(T, k - 1) + 1)
        i = i[np.abs(2 * i - k) <= w]
        diagonals.append((i, k - i))
    per_query = max(1, int(chunk_cells // max(N * (T + 1) * (T + 1), 1)))
    for start in range(0, Q, per_query):
        block = queries[start:start + per_query]
        q = block.shape[0]
        D = np.full((q, N, T + 1, T + 1), np.inf)
        D[:, :, 0, 0] = 0.0
        for i, j in diagonals:
            # Local costs of this anti-diagonal only (the band), (q, N, cells).
            diff = block[:, None, i - 1, :] - references[None, :, j - 1, :]
            cost = np.einsum("qncd,qncd->qnc", diff, diff)
            best = np.minimum(np.minimum(D[:, :, i - 1, j], D[:, :, i, j - 1]),
                              D[:, :, i - 1, j - 1])
            D[:, :, i, j] = cost + best
        out[start:start + q] = np.sqrt(D[:, :, T, T])
    return out


class DTWClassifier:
    """1-NN DTW on gestures resampled to one length.

    Parameters
    ----------
    n_frames : int or None
        Every gesture is resampled (cubic spline) to this length first; None
        keeps the lengths, which must then all be equal.
    window : float or int
        Sakoe-Chiba band, a fraction of T or frames.
    normalize : {"none", "zscore"}
        Per-gesture z-normalisation of each axis (the UCR archive's habit).

    Attributes
    ----------
    references_ : array, shape (N, T, d)
    labels_ : array, shape (N,)
    """

    def __init__(self, n_frames: int | None = 64, window: float | int = 0.1, *,
                 normalize: str = "none"):
        self.n_frames = n_frames
        self.window = window
        self.normalize = normalize

    def _prepare(self, sequences) -> np.ndarray:
        if self.normalize not in ("none", "zscore"):
            raise ValueError(f"normalize must be 'none' or 'zscore', got {self.normalize!r}")
        sequences = [np.asarray(s, dtype=np.float64).reshape(len(s), -1) for s in sequences]
        if self.normalize == "zscore":
            sequences = [(s - s.mean(axis=0)) / np.maximum(s.std(axis=0), 1e-8)
                         for s in sequences]
        if self.n_frames is None:
            lengths = {s.shape[0] for s in sequences}
            if len(lengths) != 1:
                raise ValueError(f"gestures of different lengths {sorted(lengths)[:5]}...: "
                                 "set n_frames to resample them")
            return np.stack(sequences)
        return resample_many(sequences, int(self.n_frames))

    def fit(self, sequences, labels) -> "DTWClassifier":
        """sequences: list of (n_k, d) arrays; labels: one per sequence."""
        labels = np.asarray(labels)
        self.references_ = self._prepare(sequences)
        if labels.shape != (self.references_.shape[0],):
            raise ValueError(f"{self.references_.shape[0]} gestures but {labels.shape} labels")
        self.labels_ = labels
        return self

    def distances(self, sequences) -> np.ndarray:
        """DTW distance of each gesture to every reference, shape (Q, N)."""
        if not hasattr(self, "references_"):
            raise NotFittedError("DTWClassifier is not fitted: call fit() first")
        return dtw_distances(self._prepare(sequences), self.references_, self.window)

    def predict(self, sequences) -> np.ndarray:
        """The label of the nearest reference for each gesture, shape (Q,)."""
        distances = self.distances(sequences)
        return self.labels_[np.argmin(distances, axis=1)]
