"""The Cartoon Animation Filter (Wang, Drucker, Agrawala and Cohen, SIGGRAPH 2006),
applied to the same limb group and window as the paper's method so the two can
be compared.

    x*(t) = x(t) - A sigma^2 (x conv G''_sigma)(t)

G''_sigma is the second derivative of a Gaussian of width sigma (the Laplacian
of Gaussian in one dimension; subtracting it is the "inverted LoG" of Wang et
al.), A the one amplitude parameter. The sigma^2 makes A free of units: for
x = sin(w t) the filter multiplies the motion by 1 + A (sigma w)^2 exp(-(sigma w)^2 / 2),
largest at sigma w = sqrt(2). So sigma is taken from the dominant frequency of
the group's motion in the window, sigma = sqrt(2) / w_dominant (clamped to
[1, n / 4] frames), which gives the strongest anticipation and follow-through
for the motion's own rhythm.

As with the velocity method the trajectories are relative to the group's root
and the filter output is blended in with a smooth taper over the window
(``fade``, 0 at both edges): nothing outside the window moves and positions are
continuous at its edges. The convolution reads the whole clip (``mode="nearest"``
at the clip's ends), so the filter near the window's edges sees the real motion
around it.

scipy.ndimage provides the Gaussian-derivative convolution. Why this is written
here rather than taken from a library: docs/design.md.
"""

from __future__ import annotations

import numpy as np

from workbench.checks import check_positions
from workbench.exaggeration.velocity import ExaggerationOrder, ExaggerationResult, _group, window_frames

__all__ = ["cartoon_filter", "dominant_frequency"]


def dominant_frequency(trajectories: np.ndarray, frame_time: float) -> float:
    """The frequency (Hz) with the most power in ``trajectories`` (n, K), mean and
    linear trend removed and a Hann window applied; 0.0 when nothing moves."""
    x = np.asarray(trajectories, dtype=np.float64)
    n = x.shape[0]
    t = np.arange(n)
    if n < 4:
        return 0.0
    slope = ((t - t.mean())[:, None] * (x - x.mean(axis=0))).sum(axis=0) / ((t - t.mean()) ** 2).sum()
    detrended = x - x.mean(axis=0) - slope * (t - t.mean())[:, None]
    power = (np.abs(np.fft.rfft(detrended * np.hanning(n)[:, None], axis=0)) ** 2).sum(axis=1)
    power[0] = 0.0
    if not power.max() > 1e-20 * max(1.0, float(np.abs(x).max()) ** 2):
        return 0.0
    return float(np.fft.rfftfreq(n, frame_time)[int(np.argmax(power))])


def _taper(n: int, ramp: int) -> np.ndarray:
    """1 inside, smoothstep ramps of ``ramp`` frames to 0 at both ends, shape (n,)."""
    u = np.ones(n)
    if ramp > 0:
        r = np.arange(n)
        s = np.clip(np.minimum(r, n - 1 - r) / ramp, 0.0, 1.0)
        u = s * s * (3 - 2 * s)
    return u


def cartoon_filter(positions, frame_time: float, body_map, order: ExaggerationOrder,
                   amplitude: float = 1.0) -> ExaggerationResult:
    """Apply the Cartoon Animation Filter to one group over the order's window.

    Parameters
    ----------
    positions : array (F, P, 3)
    frame_time : float
    body_map : BodyMap
    order : ExaggerationOrder
        Its group and window are used; ``magnitude`` and ``smooth`` are not (the
        amplitude is the filter's own parameter).
    amplitude : float
        A; 0 changes nothing.

    Returns
    -------
    ExaggerationResult with ``method="caf"``; ``factor`` is 1 (the filter has no
    F(t)), ``fade`` the taper, ``details`` sigma (s), the dominant frequency (Hz).
    """
    from scipy.ndimage import gaussian_filter1d

    original = check_positions(positions)
    if not np.isfinite(amplitude):
        raise ValueError(f"the amplitude must be finite, got {amplitude!r}")
    group = _group(body_map, order.group)
    n_frames = original.shape[0]
    first, stop = window_frames(n_frames, frame_time, order.start, order.duration)
    root = int(group.root)
    points = np.array([p for p in group.points if p != root], dtype=np.int64)
    relative = original[:, points] - original[:, root][:, None]  # (F, Q, 3)
    n = stop - first
    frequency = dominant_frequency(relative[first:stop].reshape(n, -1), frame_time)
    fallbacks = []
    out = original.copy()
    fade = np.zeros(n_frames)
    sigma_frames = 0.0
    if frequency > 0 and amplitude != 0:
        omega = 2 * np.pi * frequency * frame_time  # radians per frame
        sigma_frames = float(np.clip(np.sqrt(2.0) / omega, 1.0, max(1.0, n / 4)))
        curvature = gaussian_filter1d(relative, sigma_frames, axis=0, order=2, mode="nearest")
        filtered = relative - amplitude * sigma_frames ** 2 * curvature
        taper = _taper(n, max(1, min(n // 4, int(round(2 * sigma_frames)))))
        fade[first:stop] = taper
        blended = relative[first:stop] + taper[:, None, None] * (filtered[first:stop] - relative[first:stop])
        out[first:stop, points] = original[first:stop, root][:, None] + blended
    elif amplitude != 0:
        fallbacks.append({"point": root, "axis": "xyz", "reason": "still"})
    velocities = np.gradient(original - original[:, [root]], frame_time, axis=0)
    velocities_e = np.gradient(out - out[:, [root]], frame_time, axis=0)
    return ExaggerationResult(
        original=original, positions=out, frame_time=float(frame_time), order=order,
        window=(first, stop), fade=fade, factor=np.ones_like(original), fallbacks=fallbacks,
        velocities_original=velocities, velocities_exaggerated=velocities_e, method="caf",
        details={"sigma": sigma_frames * frame_time, "frequency": frequency, "amplitude": float(amplitude),
                 "points": points})
