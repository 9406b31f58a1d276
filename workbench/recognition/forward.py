"""The Forward and Backward recursions of an HMM, for batches of sequences.

Two flavours, each written once and used by training, scoring and
:class:`~workbench.recognition.model_bank.ModelBank`:

- **scaled** (Rabiner): alpha is normalised to sum 1 at every step and
  log P = sum of the log scales. Emissions enter as exp(log b - max over
  states), so a step is one matrix product and one normalisation. It fails
  (returns None) when a scale falls under 1e-280, which happens only when all
  forward mass sits in states that explain a frame extremely badly;
- **log space**: log alpha itself (the public Forward lattice), where a step
  ``log sum_i exp(a_i) A_ij`` is ``m + log(exp(a - m) @ A)`` with
  ``m = max_i a_i``: states whose forward mass is below about 1e-308 of the
  best state's count as zero in that product (their contribution is below
  double precision anyway). Always finite where a path exists; the fallback.

Shapes: log_b (..., N, T, S) frame log-likelihoods log b_i(o_t) for N
sequences; startprob (..., S) and transmat (..., S, S) with the same leading
axes (none for one model, (K,) for K stacked models).
"""

from __future__ import annotations

import numpy as np

__all__ = ["logsumexp", "log_forward", "log_backward", "scaled_forward", "scaled_backward",
           "forward_scores"]

# Smallest per-step scale the scaled recursion accepts.
_MIN_SCALE = 1e-280


def logsumexp(values: np.ndarray, axis: int) -> np.ndarray:
    """log sum exp along ``axis`` with the shift by the maximum (-inf safe)."""
    shift = values.max(axis=axis, keepdims=True)
    shift = np.where(np.isfinite(shift), shift, 0.0)
    with np.errstate(divide="ignore", under="ignore"):
        total = np.log(np.exp(values - shift).sum(axis=axis, keepdims=True)) + shift
    return np.squeeze(total, axis=axis)


def _log_step(log_x, matrix):
    """log(exp(log_x) @ matrix) for log_x (..., N, S), matrix (..., S, S) >= 0."""
    shift = log_x.max(axis=-1, keepdims=True)
    shift = np.where(np.isfinite(shift), shift, 0.0)
    with np.errstate(divide="ignore", under="ignore"):
        return np.log(np.exp(log_x - shift) @ matrix) + shift


def log_forward(startprob, transmat, log_b) -> np.ndarray:
    """The Forward lattice log alpha (..., N, T, S)."""
    T = log_b.shape[-2]
    log_alpha = np.empty_like(log_b)
    with np.errstate(divide="ignore"):
        log_alpha[..., 0, :] = np.log(startprob)[..., None, :] + log_b[..., 0, :]
    for t in range(1, T):
        log_alpha[..., t, :] = _log_step(log_alpha[..., t - 1, :], transmat) + log_b[..., t, :]
    return log_alpha


def log_backward(transmat, log_b) -> np.ndarray:
    """The Backward lattice log beta (..., N, T, S)."""
    T = log_b.shape[-2]
    log_beta = np.zeros_like(log_b)
    transposed = np.swapaxes(transmat, -1, -2)
    for t in range(T - 2, -1, -1):
        log_beta[..., t, :] = _log_step(log_b[..., t + 1, :] + log_beta[..., t + 1, :], transposed)
    return log_beta


def _shifted_emissions(log_b):
    """exp(log_b - max over states) laid out time first (T, ..., N, S), and
    the shifts (..., N, T); None when a frame is impossible in every state."""
    shift = log_b.max(axis=-1)
    if not np.all(np.isfinite(shift)):
        return None, None
    with np.errstate(under="ignore"):
        B = np.exp(log_b - shift[..., None])
    return np.ascontiguousarray(np.moveaxis(B, -2, 0)), shift


def scaled_forward(startprob, transmat, log_b):
    """Scaled Forward: (alpha_hat (T, ..., N, S), scales (T, ..., N, 1), B,
    log P (..., N)), or None when a scale underflows. alpha_hat is time
    first (contiguous per step); B is the shifted emissions, reused by
    :func:`scaled_backward`."""
    B, shift = _shifted_emissions(log_b)
    if B is None:
        return None
    T = B.shape[0]
    alpha = np.empty_like(B)
    scales = np.empty(B.shape[:-1] + (1,))
    # np.add.reduce rather than np.sum: the loop runs T times on small arrays,
    # where np.sum's Python wrapper costs more than the sum.
    with np.errstate(under="ignore", divide="ignore", invalid="ignore", over="ignore"):
        np.multiply(startprob[..., None, :], B[0], out=alpha[0])
        np.add.reduce(alpha[0], axis=-1, keepdims=True, out=scales[0])
        np.divide(alpha[0], scales[0], out=alpha[0])
        for t in range(1, T):
            np.matmul(alpha[t - 1], transmat, out=alpha[t])
            np.multiply(alpha[t], B[t], out=alpha[t])
            np.add.reduce(alpha[t], axis=-1, keepdims=True, out=scales[t])
            np.divide(alpha[t], scales[t], out=alpha[t])
    # One underflowed scale spoils every later step: check them all once.
    if not (np.all(scales >= _MIN_SCALE) and np.all(np.isfinite(scales))):
        return None
    log_p = np.log(scales[..., 0]).sum(axis=0) + shift.sum(axis=-1)
    return alpha, scales, B, log_p


def scaled_backward(transmat, B, scales):
    """Scaled Backward beta_hat (T, ..., N, S) matching :func:`scaled_forward`:
    gamma_t = alpha_hat_t * beta_hat_t. Also returns (B beta_hat / scale)
    (T, ..., N, S), the right factor of the expected transitions. None when
    a value overflows."""
    T = B.shape[0]
    beta = np.empty_like(B)
    right = np.empty_like(B)
    beta[T - 1] = 1.0
    transposed = np.swapaxes(transmat, -1, -2)
    with np.errstate(under="ignore", over="ignore", invalid="ignore"):
        for t in range(T - 1, 0, -1):
            np.multiply(B[t], beta[t], out=right[t])
            np.divide(right[t], scales[t], out=right[t])
            np.matmul(right[t], transposed, out=beta[t - 1])
    if not np.all(np.isfinite(beta)):
        return None
    right[0] = 0.0
    return beta, right


def forward_scores(startprob, transmat, log_b, *, end_in_last_state: bool = False) -> np.ndarray:
    """log P(O | lambda) (..., N): scaled when it holds, else in log space.

    ``end_in_last_state``: only paths that end in the last state count (a
    left-right template must be walked to its end, as DTW must reach the
    last frame): log P(O, q_T = S - 1 | lambda)."""
    result = scaled_forward(startprob, transmat, log_b)
    if result is not None:
        if not end_in_last_state:
            return result[3]
        with np.errstate(divide="ignore"):
            return result[3] + np.log(result[0][-1][..., -1])
    log_alpha = log_forward(startprob, transmat, log_b)[..., -1, :]
    return log_alpha[..., -1] if end_in_last_state else logsumexp(log_alpha, axis=-1)
