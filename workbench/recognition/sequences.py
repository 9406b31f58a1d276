"""Input checks for HMM sequences: one rule for fit, score and the model bank."""

from __future__ import annotations

import numpy as np

__all__ = ["as_batches"]


def as_batches(X) -> list[np.ndarray]:
    """Sequences as a list of (N_k, T_k, d) float arrays, one per distinct length.

    X is an array (N, T, d), one sequence (T, d), or a list of (T_k, d) arrays
    with the same d. Raises ValueError for empty, ragged-width or non-finite input.
    """
    if isinstance(X, np.ndarray) and X.ndim == 3:
        batches = [np.ascontiguousarray(X, dtype=np.float64)]
    else:
        if isinstance(X, np.ndarray) and X.ndim == 2:
            X = [X]
        sequences = [np.asarray(seq, dtype=np.float64) for seq in X]
        if not sequences:
            raise ValueError("no sequences given: need at least one (n_frames, n_features) array")
        for index, seq in enumerate(sequences):
            if seq.ndim != 2:
                raise ValueError(
                    f"sequence {index} must be 2-D (n_frames, n_features), got shape {seq.shape}")
        widths = {seq.shape[1] for seq in sequences}
        if len(widths) != 1:
            raise ValueError(f"sequences have different numbers of features: {sorted(widths)}")
        by_length: dict[int, list[np.ndarray]] = {}
        for seq in sequences:
            by_length.setdefault(seq.shape[0], []).append(seq)
        batches = [np.stack(group) for _, group in sorted(by_length.items())]
    for batch in batches:
        if batch.shape[0] == 0 or batch.shape[1] == 0 or batch.shape[2] == 0:
            raise ValueError(f"empty sequence batch of shape {batch.shape}")
        if not np.all(np.isfinite(batch)):
            raise ValueError("sequences contain NaN or infinite values")
    return batches
