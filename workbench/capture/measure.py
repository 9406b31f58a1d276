"""Magnitude and duration of a gesture (paper section 4.2).

The order is the stretch where B is held. Its size comes from a double
integration of the acceleration over that stretch:

1. gravity: the remote's reading at rest just before the press and just after
   the release (up to ``REST_WINDOW_S`` each side, the quietest part of it),
   interpolated linearly across the order, is subtracted, leaving the hand's
   own acceleration in the remote's frame (in m/s^2);
2. velocity: the cumulative trapezoidal integral; the hand is at rest at the
   press and at the release, so whatever velocity is left at the release is
   drift (a gravity estimate a little off, sensor bias): it is removed as a
   linear ramp, giving zero velocity at both ends;
3. displacement: the cumulative integral of that velocity.

``displacement_m`` is the largest distance of the hand from where it was at
the press: the length of a swipe, the diameter of a circle, the reach of a
shake, so that every kind of gesture has a size. The remote's orientation is
taken as constant during the order (a wrist turning in the middle of a gesture
leaks a little gravity into the estimate).

``magnitude_from_displacement`` maps that size to the exaggeration magnitude B
of the velocity curve (the maximum of F(t), section 5.1) by

    B = 1 + (MAX_MAGNITUDE - 1) * (1 - 2 ** (-d / FULL_SWING_M))

which is 1 (no exaggeration) for no movement, grows with the movement, gives
3, the paper's figures' value, for a full arm swing of FULL_SWING_M = 0.6 m,
and levels off below MAX_MAGNITUDE = 5 for very large movements.

Duration = frame count / rate, over the press window.

Why this is written here rather than taken from a library: docs/design.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from workbench.capture.recording import BUTTON_B, Recording

STANDARD_GRAVITY = 9.80665
FULL_SWING_M = 0.6
MAX_MAGNITUDE = 5.0
REST_WINDOW_S = 0.3
# Within the rest windows, keep the samples closest to the window's median.
_REST_KEEP = 0.6


def magnitude_from_displacement(metres: float) -> float:
    """Exaggeration magnitude for a gesture of size ``metres`` (see module docstring)."""
    metres = float(metres)
    if not np.isfinite(metres) or metres < 0:
        raise ValueError(f"displacement must be a finite, non-negative number of metres, "
                         f"got {metres!r}")
    return 1.0 + (MAX_MAGNITUDE - 1.0) * (1.0 - 2.0 ** (-metres / FULL_SWING_M))


@dataclass(frozen=True)
class Measurement:
    """What section 4.2 takes from a gesture.

    magnitude : float         exaggeration magnitude B (1 ... MAX_MAGNITUDE)
    displacement_m : float    largest distance from the start of the order, metres
    duration_s : float        frame count / rate of the order
    n_samples : int           samples in the order (press to release)
    path_length_m : float     length of the integrated path
    net_displacement_m : tuple  end minus start, (x, y, z) in the remote's frame
    window : tuple            (first, stop) sample indices of the order
    gravity_g : tuple         the at-rest reading used for gravity, (x, y, z) in g
    rest_samples : int        how many at-rest samples gave it
    """

    magnitude: float
    displacement_m: float
    duration_s: float
    n_samples: int
    path_length_m: float
    net_displacement_m: tuple
    window: tuple
    gravity_g: tuple
    rest_samples: int

    def to_json(self) -> dict:
        data = asdict(self)
        for key in ("net_displacement_m", "window", "gravity_g"):
            data[key] = list(data[key])
        return data


@dataclass(frozen=True)
class Integration:
    """The integration's arrays over the order: t (m,), acceleration (m, 3) m/s^2
    (gravity removed), velocity (m, 3) m/s (drift removed), position (m, 3) m."""

    t: np.ndarray
    acceleration: np.ndarray
    velocity: np.ndarray
    position: np.ndarray


def _cumtrapz(values, t):
    steps = np.diff(t)[:, None] * 0.5 * (values[1:] + values[:-1])
    return np.concatenate([np.zeros((1, values.shape[1])), np.cumsum(steps, axis=0)])


def _rest_reading(accel) -> np.ndarray | None:
    """Mean of the quietest samples of a rest stretch (m, 3), or None when empty."""
    if accel.shape[0] == 0:
        return None
    distance = np.linalg.norm(accel - np.median(accel, axis=0), axis=1)
    keep = max(1, int(round(_REST_KEEP * accel.shape[0])))
    return accel[np.argsort(distance, kind="stable")[:keep]].mean(axis=0)


def integrate(recording: Recording, button: int = BUTTON_B):
    """Double integration over the press window; returns (Integration, gravity (3,) g,
    number of rest samples used, window)."""
    first, stop = recording.press_window(button)
    if stop - first < 3:
        raise ValueError(f"the order has {stop - first} samples; at least 3 are needed "
                         "to integrate it")
    accel, t = recording.accel, recording.t
    rest = max(1, int(round(REST_WINDOW_S * recording.rate)))
    before = accel[max(0, first - rest):first]
    after = accel[stop:stop + rest]
    if before.shape[0] == 0 and after.shape[0] == 0:
        # B held over the whole file (or no buttons): its first and last
        # few samples are the closest thing to rest there is.
        edge = max(1, min(rest, (stop - first) // 10))
        before, after = accel[first:first + edge], accel[stop - edge:stop]
    g_before, g_after = _rest_reading(before), _rest_reading(after)
    g_before = g_after if g_before is None else g_before
    g_after = g_before if g_after is None else g_after
    window_t = t[first:stop]
    fraction = ((window_t - window_t[0]) / (window_t[-1] - window_t[0]))[:, None]
    gravity = (1 - fraction) * g_before + fraction * g_after
    linear = (accel[first:stop] - gravity) * STANDARD_GRAVITY
    velocity = _cumtrapz(linear, window_t)
    velocity = velocity - fraction * velocity[-1]
    position = _cumtrapz(velocity, window_t)
    mean_gravity = 0.5 * (g_before + g_after)
    return (Integration(window_t, linear, velocity, position), mean_gravity,
            int(before.shape[0] + after.shape[0]), (first, stop))


def measure(recording: Recording, button: int = BUTTON_B) -> Measurement:
    """Magnitude, displacement and duration of the order in ``recording``."""
    integration, gravity, rest_samples, (first, stop) = integrate(recording, button)
    position = integration.position
    displacement = float(np.max(np.linalg.norm(position, axis=1)))
    path = float(np.sum(np.linalg.norm(np.diff(position, axis=0), axis=1)))
    return Measurement(
        magnitude=magnitude_from_displacement(displacement),
        displacement_m=displacement,
        duration_s=(stop - first) / float(recording.rate),
        n_samples=stop - first,
        path_length_m=path,
        net_displacement_m=tuple(float(v) for v in position[-1]),
        window=(first, stop),
        gravity_g=tuple(float(v) for v in gravity),
        rest_samples=rest_samples,
    )
