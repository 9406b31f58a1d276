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

__all__ = ["dtw_distances", "DTWClassifier", "band_width", "dtw_pair", "RawDTWClassifier"]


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


def dtw_pair(query, reference, window: int | None = None) -> float:
    """DTW distance of two sequences of any lengths, (n, d) and (m, d), squared
    Euclidean local cost, a band of ``window`` samples (None: no band) about
    the two diagonals that join the corners: cell (i, j) is allowed when
    ``-(max(0, n - m) + window) < j - i < max(0, m - n) + window``, so the
    end is always reachable (dtaidistance's band).

    The fast path is dtaidistance's C implementation when it is installed (it
    agrees with this recurrence); otherwise numpy, one anti-diagonal at a time."""
    # copies: the C code wants writable, contiguous buffers
    query = np.array(query, dtype=np.float64, order="C").reshape(len(query), -1)
    reference = np.array(reference, dtype=np.float64, order="C").reshape(len(reference), -1)
    n, m = query.shape[0], reference.shape[0]
    try:
        from dtaidistance import dtw_ndim
    except ImportError:
        dtw_ndim = None
    if dtw_ndim is not None:
        return float(dtw_ndim.distance_fast(query, reference,
                                            window=None if window is None else int(window)))
    cost = ((query[:, None, :] - reference[None, :, :]) ** 2).sum(axis=2)
    if window is not None:
        i, j = np.indices((n, m))
        offset = j - i
        inside = (offset > -(max(0, n - m) + int(window))) & (offset < max(0, m - n) + int(window))
        cost = np.where(inside, cost, np.inf)
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for k in range(2, n + m + 1):
        i = np.arange(max(1, k - m), min(n, k - 1) + 1)
        j = k - i
        D[i, j] = cost[i - 1, j - 1] + np.minimum(np.minimum(D[i - 1, j], D[i, j - 1]),
                                                  D[i - 1, j - 1])
    return float(np.sqrt(D[n, m]))


class RawDTWClassifier:
    """1-NN DTW on the sequences as recorded (no resampling), a band of
    ``window`` (fraction of the longer sequence) or none (``window=None``).

    Parameters
    ----------
    window : float or None
    normalize : {"none", "mean"}
        "mean" removes each sequence's per-axis mean first.
    prepare : callable (n, d) -> (m, d), optional
        Applied to every sequence first (for example cutting still ends).
    """

    def __init__(self, window: float | None = 0.1, *, normalize: str = "none",
                 prepare=None):
        self.window = window
        self.normalize = normalize
        self.prepare = prepare

    def _prepare(self, sequences):
        if self.normalize not in ("none", "mean"):
            raise ValueError(f"normalize must be 'none' or 'mean', got {self.normalize!r}")
        out = [np.asarray(s, dtype=np.float64).reshape(len(s), -1) for s in sequences]
        if self.prepare is not None:
            out = [self.prepare(s) for s in out]
        if self.normalize == "mean":
            out = [s - s.mean(axis=0) for s in out]
        return out

    def fit(self, sequences, labels) -> "RawDTWClassifier":
        self.references_ = self._prepare(sequences)
        self.labels_ = np.asarray(labels)
        if self.labels_.shape != (len(self.references_),):
            raise ValueError(f"{len(self.references_)} gestures but {self.labels_.shape} labels")
        return self

    def distances(self, sequences) -> np.ndarray:
        if not hasattr(self, "references_"):
            raise ValueError("RawDTWClassifier is not fitted: call fit() first")
        queries = self._prepare(sequences)
        out = np.empty((len(queries), len(self.references_)))
        for q, query in enumerate(queries):
            for r, reference in enumerate(self.references_):
                window = (None if self.window is None else
                          int(np.ceil(float(self.window) * max(len(query), len(reference)))))
                out[q, r] = dtw_pair(query, reference, window)
        return out

    def predict(self, sequences) -> np.ndarray:
        return self.labels_[np.argmin(self.distances(sequences), axis=1)]
