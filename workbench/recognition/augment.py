"""Training-set augmentation from one gesture (paper section 4.1).

The user performs a gesture once; noisy copies stand in for more samples. The
signal-to-noise ratio is per axis, ``SNR = var(signal) / var(noise)``
(the paper's definition):

- Gaussian noise: ``sigma^2 = var / SNR``.
- Uniform noise on ``[-w, w]``: ``w^2 / 3 = var / SNR``, so ``w = sqrt(3 var / SNR)``.

A constant axis (variance 0) gets no noise. Other augmentations, each off by
default and applied before the noise, keep the door open to compare them with
plain noise: a smooth monotone time warp, a small random rotation of the remote
and an amplitude change. The noise level is always taken from the original
gesture, so that the SNR means the same thing whatever else is switched on.

Glossary (shapes)
-----------------
n   samples of the gesture;   d   axes (3 for a remote, 1 for a UCR axis)
C   ``n_copies``

Why this is written here rather than taken from a library: docs/design.md.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NOISE_KINDS", "noise_scale", "augment", "time_warp", "rotate", "scale_amplitude"]

NOISE_KINDS = ("gaussian", "uniform", "none")


def _as_gesture(sequence) -> np.ndarray:
    array = np.asarray(sequence, dtype=np.float64)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[0] == 0:
        raise ValueError(f"a gesture must be an array of shape (n, d) with n >= 1, "
                         f"got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError("a gesture contains NaN or infinite values")
    return array


def noise_scale(sequence, snr: float, kind: str = "gaussian") -> np.ndarray:
    """The per-axis noise parameter for a given SNR.

    Parameters
    ----------
    sequence : array, shape (n, d)
    snr : float
        Signal variance / noise variance, > 0.
    kind : {"gaussian", "uniform", "none"}

    Returns
    -------
    array, shape (d,)
        The standard deviation (gaussian) or the half-width ``w`` (uniform) of
        the noise on every axis; zeros for "none".
    """
    array = _as_gesture(sequence)
    if kind not in NOISE_KINDS:
        raise ValueError(f"noise kind must be one of {NOISE_KINDS}, got {kind!r}")
    if kind == "none":
        return np.zeros(array.shape[1])
    if not np.isfinite(snr) or snr <= 0:
        raise ValueError(f"snr must be a positive number, got {snr}")
    variance = array.var(axis=0)
    if kind == "gaussian":
        return np.sqrt(variance / snr)
    return np.sqrt(3.0 * variance / snr)


def time_warp(sequence, strength: float, rng: np.random.Generator) -> np.ndarray:
    """Resample the gesture along a random smooth monotone warp of time.

    The warp is ``u -> u + a u (1 - u)`` on normalised time ``u`` in [0, 1],
    with ``a`` uniform in ``[-strength, strength]`` (``strength < 1`` keeps it
    monotone): the ends stay put, the middle speeds up or slows down by up to
    ``strength / 4`` of the duration. Shape (n, d) in and out.
    """
    array = _as_gesture(sequence)
    if not 0.0 <= strength < 1.0:
        raise ValueError(f"time warp strength must be in [0, 1), got {strength}")
    n = array.shape[0]
    if n < 2 or strength == 0.0:
        return array.copy()
    u = np.linspace(0.0, 1.0, n)
    a = rng.uniform(-strength, strength)
    warped = u + a * u * (1.0 - u)
    return np.stack([np.interp(warped, u, column) for column in array.T], axis=1)


def _rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    x, y, z = axis
    skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * skew + (1.0 - np.cos(angle)) * skew @ skew


def rotate(sequence, max_degrees: float, rng: np.random.Generator) -> np.ndarray:
    """Rotate every sample by one random rotation of at most ``max_degrees``
    (the remote held slightly differently). 3 axes: a random axis (Rodrigues);
    2 axes: in their plane; 1 axis: an error (a rotation needs two axes)."""
    array = _as_gesture(sequence)
    if max_degrees == 0.0:
        return array.copy()
    angle = np.deg2rad(rng.uniform(-max_degrees, max_degrees))
    d = array.shape[1]
    if d == 3:
        matrix = _rotation_matrix(rng.normal(size=3) + 1e-12, angle)
    elif d == 2:
        c, s = np.cos(angle), np.sin(angle)
        matrix = np.array([[c, -s], [s, c]])
    else:
        raise ValueError(f"a rotation needs 2 or 3 axes, the gesture has {d}")
    return array @ matrix.T


def scale_amplitude(sequence, spread: float, rng: np.random.Generator) -> np.ndarray:
    """Scale the gesture about its mean by a factor uniform in
    ``[1 - spread, 1 + spread]`` (a smaller or larger movement)."""
    array = _as_gesture(sequence)
    if not 0.0 <= spread < 1.0:
        raise ValueError(f"amplitude spread must be in [0, 1), got {spread}")
    if spread == 0.0:
        return array.copy()
    mean = array.mean(axis=0)
    return mean + (array - mean) * rng.uniform(1.0 - spread, 1.0 + spread)


def augment(sequence, n_copies: int, snr: float, kind: str = "gaussian", seed: int = 0, *,
            time_warp_strength: float = 0.0, rotation_deg: float = 0.0,
            amplitude: float = 0.0) -> np.ndarray:
    """Noisy copies of one gesture.

    Parameters
    ----------
    sequence : array, shape (n, d) or (n,)
        The one recorded gesture.
    n_copies : int
        Copies to make (C >= 1). The original itself is not included.
    snr : float
        Per-axis signal variance / noise variance.
    kind : {"gaussian", "uniform", "none"}
        Noise distribution.
    seed : int
        Seed of the random generator: the same seed gives the same copies.
    time_warp_strength, rotation_deg, amplitude : float
        Optional extra augmentations applied to each copy before the noise
        (see :func:`time_warp`, :func:`rotate`, :func:`scale_amplitude`); 0 = off.

    Returns
    -------
    array, shape (C, n, d)
    """
    array = _as_gesture(sequence)
    if int(n_copies) < 1:
        raise ValueError(f"n_copies must be >= 1, got {n_copies}")
    scale = noise_scale(array, snr, kind)
    rng = np.random.default_rng(seed)
    n_copies = int(n_copies)
    if time_warp_strength or rotation_deg or amplitude:
        copies = np.empty((n_copies,) + array.shape)
        for index in range(n_copies):
            copy = time_warp(array, time_warp_strength, rng)
            copy = rotate(copy, rotation_deg, rng)
            copies[index] = scale_amplitude(copy, amplitude, rng)
    else:
        copies = np.broadcast_to(array, (n_copies,) + array.shape).copy()
    shape = copies.shape
    if kind == "gaussian":
        copies += rng.normal(size=shape) * scale
    elif kind == "uniform":
        copies += rng.uniform(-1.0, 1.0, size=shape) * scale
    return copies
