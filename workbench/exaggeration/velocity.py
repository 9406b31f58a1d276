"""Velocity-curve exaggeration, the paper's section 5.1.

For each coordinate of each point of the selected limb group, taken relative to
the group's root joint and shifted to start at 0 on the window [0, T]:

    s(t)    the trajectory, fitted with a cubic spline (scipy ``CubicSpline``)
    v(t)    = s'(t), the spline's derivative
    F(t)    = a t^2 + b t + c,  c = F0 = 1,  max F = B (the magnitude),
            integral_0^T F v dt = s(T)   (the displacement is kept)
    s_e(t)  = integral_0^t F v

With I1 = integral t v dt and I2 = integral t^2 v dt:

    b = 4 (B - 1) I1 / I2,   a = -4 (B - 1) I1^2 / I2^2,   peak at t* = I2 / (2 I1).

Choices the paper leaves open, made here:

- B < 1 is allowed: a is then > 0 and B is the trough of F (the motion is
  damped instead of exaggerated); B = 1 gives F = 1.

- Integrals are exact: the spline's knots are the frames, so on every interval
  F v is a polynomial of degree <= 5 and three-point Gauss-Legendre quadrature
  integrates it exactly (to rounding). Hence s_e(T) = s(T) to ~1e-12.
- Fall-back: a coordinate whose quadratic cannot meet the conditions keeps
  F = 1 (it is not changed) and is listed in ``ExaggerationResult.fallbacks`` with
  the reason: ``"still"`` (it does not move relative to the root), ``"no peak"``
  (I1 or I2 ~ 0: it goes back and forth), ``"peak outside"`` (t* outside
  [T / 20, T]; below T / 20 the quadratic's curvature explodes), ``"overshoot"``
  (solved, but the exaggerated coordinate would leave the original path by more
  than OVERSHOOT_LIMIT x max(|B - 1|, 0.5) x its extent over the window: the
  far end of a steep quadratic reverses small velocities hundreds of times).
- The smooth variant (``order.smooth``) uses the cubic
  F(t) = 1 + lam h(u), h(u) = u (1 - u) (J2 - J1 u), u = t / T,
  J1 = integral u(1-u) v dt, J2 = integral u^2(1-u) v dt: integral h v dt = 0
  for any lam, so the displacement is kept; F(0) = F(T) = 1 (no velocity jump at
  the end of the window); lam is chosen so that the larger lobe of lam h peaks at
  B - 1, hence max F = B and 2 - B <= F <= B. Its only fall-back is h = 0
  (``"no peak"``).
- ``fade`` (F,) is the median over the changed coordinates of (F - 1) / (B - 1),
  clipped to [0, 1]: 0 outside the window, rising and falling with the
  exaggeration. The mesh deformation scales its growth with it.

After its peak the paper's F(t) falls below 1, and below 0 on long windows or
large B: the coordinate then runs backwards along its path (the displacement
over the window is still kept). ``workbench.pipeline.core.negative_factor``
finds those frames. Why this is written here rather than taken from a library:
docs/design.md.

Glossary (shapes): F frames, P points (joints and End Sites), K = 3 x the number
of exaggerated points, n frames in the window.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.checks import check_positions

__all__ = ["ExaggerationOrder", "ExaggerationResult", "exaggerate", "window_frames",
           "segment_stretch", "segment_lengths", "FALLBACK_REASONS"]

FALLBACK_REASONS = ("still", "no peak", "peak outside", "overshoot")
# A solved coordinate may leave its original path by at most this many times
# its extent over the window, times max(|B - 1|, 0.5): beyond it the quadratic's
# far end (F(T) << 0 when t* is close to 0, or a punch that goes out and back)
# throws the joint meters away and stretches a limb tenfold. A constant-velocity
# move departs by about 0.3 |B - 1| x its extent, well inside.
OVERSHOOT_LIMIT = 2.0
_AXES = "xyz"
# Three-point Gauss-Legendre nodes and weights on [-1, 1]: exact to degree 5.
_GAUSS_X = np.array([-np.sqrt(3 / 5), 0.0, np.sqrt(3 / 5)])
_GAUSS_W = np.array([5 / 9, 8 / 9, 5 / 9])


@dataclass(frozen=True)
class ExaggerationOrder:
    """What to exaggerate: a limb group, the magnitude B (max of F), and the window
    [start, start + duration] in seconds. ``smooth`` picks the variant with F(T) = 1."""

    group: str
    magnitude: float
    start: float
    duration: float
    smooth: bool = False


@dataclass(frozen=True, eq=False)
class ExaggerationResult:
    """The outcome of an exaggeration.

    Attributes
    ----------
    original : array (F, P, 3)      positions before, file units
    positions : array (F, P, 3)     positions after
    frame_time : float              seconds per frame
    order : ExaggerationOrder
    window : (first, stop)          frame indices, ``stop`` exclusive
    fade : array (F,)               how strongly each frame is exaggerated, in [0, 1]
    factor : array (F, P, 3)        F(t) per coordinate; 1 outside the window and group
    fallbacks : list of dict        point (index), axis, reason for each unchanged coordinate
    velocities_original : (F, P, 3)     velocity relative to the group root (units/s)
    velocities_exaggerated : (F, P, 3)  F(t) times it
    method : str                    "paper", "smooth" or "caf"
    """

    original: np.ndarray
    positions: np.ndarray
    frame_time: float
    order: ExaggerationOrder
    window: tuple
    fade: np.ndarray
    factor: np.ndarray
    fallbacks: list = field(default_factory=list)
    velocities_original: np.ndarray | None = None
    velocities_exaggerated: np.ndarray | None = None
    method: str = "paper"
    details: dict = field(default_factory=dict)

    @property
    def frames_changed(self) -> int:
        moved = np.abs(self.positions - self.original).max(axis=(1, 2)) > 1e-9
        return int(moved.sum())

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.positions.shape[0]) * self.frame_time


# Far beyond any cartoon (the measured gestures give 1 to 5): a larger B only
# overflows the positions.
MAGNITUDE_LIMIT = 100.0


def window_frames(n_frames: int, frame_time: float, start: float, duration: float) -> tuple[int, int]:
    """The frames (first, stop) of the window [start, start + duration], clipped to the clip.

    Raises ValueError when fewer than 3 frames remain.
    """
    if not (np.isfinite(start) and np.isfinite(duration)) or duration <= 0:
        raise ValueError(f"the window needs a finite start and a positive duration, got "
                         f"start={start}, duration={duration}")
    # Clipped as floats first: a huge start or duration (1e308) overflows to
    # infinity, which no integer holds.
    with np.errstate(over="ignore"):
        first = int(round(float(np.clip(start / frame_time, 0, n_frames))))
        last = int(round(float(np.clip((start + duration) / frame_time, -1, n_frames - 1))))
    if last - first + 1 < 3:
        raise ValueError(f"the window [{start:g} s, {start + duration:g} s] holds {max(0, last - first + 1)} "
                         f"frame(s) of a {n_frames * frame_time:g} s clip ({n_frames} frames); "
                         f"it needs at least 3")
    return first, last + 1


def _group(body_map, name: str):
    try:
        return body_map.groups[name]
    except KeyError:
        raise ValueError(f"unknown limb group {name!r}; expected one of {', '.join(body_map.groups)}") from None


def _quadrature(t: np.ndarray):
    """Gauss points (m, 3) and weights (m, 3) on each interval between frames."""
    left, h = t[:-1, None], np.diff(t)[:, None]
    return left + (h / 2) * (_GAUSS_X[None] + 1), (h / 2) * _GAUSS_W[None]


def _solve_paper(T, I1, I2, B, moving):
    """a, b per coordinate and the fallback reason ('' when solved)."""
    reasons = np.full(I1.shape, "", dtype=object)
    scale = np.maximum(moving, 1e-300)
    no_peak = (np.abs(I1) < 1e-9 * T * scale) | (np.abs(I2) < 1e-9 * T * T * scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = I2 / (2 * I1)
        b = 4 * (B - 1) * I1 / I2
        a = -4 * (B - 1) * I1 ** 2 / I2 ** 2
    outside = ~no_peak & ~((t_star >= T / 20) & (t_star <= T))
    reasons[outside] = "peak outside"
    reasons[no_peak] = "no peak"
    return a, b, reasons


def _smooth_shape(u: np.ndarray, J1, J2):
    """h(u) = u (1 - u) (J2 - J1 u) for u (..., 1) and coefficients (K,)."""
    return u * (1 - u) * (J2 - J1 * u)


def _smooth_extremes(J1, J2):
    """Max and min of h(u) = J1 u^3 - (J1 + J2) u^2 + J2 u on [0, 1], exactly.

    The extremes are at u = 0, 1 (h = 0) or at the roots of
    h'(u) = 3 J1 u^2 - 2 (J1 + J2) u + J2 inside [0, 1].
    """
    qa, qb, qc = 3 * J1, -2 * (J1 + J2), J2
    disc = np.maximum(qb * qb - 4 * qa * qc, 0.0)
    # The roots as q / qa and qc / q with q = -(qb + sign(qb) sqrt(disc)) / 2: no
    # difference of nearly equal numbers. (-qb +- sqrt(disc)) / (2 qa) loses the root
    # near J2 / (2 (J1 + J2)) when J1 is tiny beside J2, as for a move out and back
    # whose halves mirror each other (J1 is 0 but for rounding): the peak of F then
    # missed B by a few per cent. qa = 0 (h is quadratic) needs no case of its own.
    q = -0.5 * (qb + np.where(qb >= 0, 1.0, -1.0) * np.sqrt(disc))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = [q / qa, qc / q]
    values = [np.zeros_like(J1)]
    for u in roots:
        u = np.where(np.isfinite(u), np.clip(u, 0.0, 1.0), 0.0)
        values.append(_smooth_shape(u, J1, J2))
    values = np.stack(values)
    return values.max(axis=0), values.min(axis=0)


def exaggerate(positions, frame_time: float, body_map, order: ExaggerationOrder) -> ExaggerationResult:
    """Exaggerate the velocity curves of one limb group over a window.

    Parameters
    ----------
    positions : array (F, P, 3)
        Global positions from forward kinematics (any unit).
    frame_time : float
        Seconds per frame.
    body_map : BodyMap
    order : ExaggerationOrder

    Returns
    -------
    ExaggerationResult (new arrays; the input is not modified).
    """
    from scipy.interpolate import CubicSpline

    original = check_positions(positions)
    B = float(order.magnitude)
    if not (np.isfinite(B) and 0 < B <= MAGNITUDE_LIMIT):
        raise ValueError(f"the magnitude must be a positive number up to {MAGNITUDE_LIMIT:g}, "
                         f"got {order.magnitude!r}")
    group = _group(body_map, order.group)
    n_frames, n_points, _ = original.shape
    first, stop = window_frames(n_frames, frame_time, order.start, order.duration)
    root = int(group.root)
    points = np.array([p for p in group.points if p != root], dtype=np.int64)
    if len(points) == 0 or points.max() >= n_points:
        raise ValueError(f"group {order.group!r} has no points inside positions of {n_points} points")

    t = np.arange(stop - first) * frame_time
    T = float(t[-1])
    relative = original[first:stop, points] - original[first:stop, root][:, None]
    s = (relative - relative[0]).reshape(len(t), -1)  # (n, K)
    spline = CubicSpline(t, s, axis=0)
    tg, wg = _quadrature(t)  # (m, 3)
    vg = spline(tg.ravel(), 1).reshape(tg.shape + (-1,))  # (m, 3, K)
    integrate = lambda f: np.einsum("mg,mgk->k", wg * f, vg)  # noqa: E731  integral f(t) v dt
    moving = np.abs(np.diff(s, axis=0)).sum(axis=0)  # (K,) how far each coordinate travels
    size = max(float(np.ptp(original[first], axis=0).max()), 1e-12)
    still = moving < 1e-9 * size

    K = s.shape[1]
    if order.smooth:
        u_g, u = tg / T, t / T
        J1 = integrate(u_g * (1 - u_g))
        J2 = integrate(u_g ** 2 * (1 - u_g))
        reasons = np.full(K, "", dtype=object)
        high, low = _smooth_extremes(J1, J2)
        # The lobe of larger size carries the peak: then |F - 1| <= B - 1 everywhere.
        lobe = np.where(high >= -low, high, low)
        reasons[np.abs(lobe) <= 1e-12 * np.maximum(moving, 1e-300)] = "no peak"
        ok = (reasons == "") & ~still
        lam = np.where(ok, (B - 1) / np.where(ok, lobe, 1.0), 0.0)
        F_frames = 1 + lam * _smooth_shape(u[:, None], J1, J2)
        F_gauss = 1 + lam * _smooth_shape(u_g[..., None], J1, J2)
        coefficients = {"lam": lam, "J1": J1, "J2": J2}
    else:
        I1 = integrate(tg)
        I2 = integrate(tg ** 2)
        a, b, reasons = _solve_paper(T, I1, I2, B, moving)
        ok = (reasons == "") & ~still
        a, b = np.where(ok, a, 0.0), np.where(ok, b, 0.0)
        F_frames = 1 + b * t[:, None] + a * t[:, None] ** 2
        F_gauss = 1 + b * tg[..., None] + a * tg[..., None] ** 2
        coefficients = {"a": a, "b": b, "I1": I1, "I2": I2}
    if B == 1.0:
        ok = np.zeros(K, dtype=bool)
        F_frames, F_gauss = np.ones_like(F_frames), np.ones_like(F_gauss)
    reasons[still] = "still"

    # s_e at each frame: cumulative exact integrals of F v over the intervals.
    steps = np.einsum("mg,mgk->mk", wg, F_gauss * vg)
    s_e = np.vstack([np.zeros((1, K)), np.cumsum(steps, axis=0)])
    if B != 1.0:
        departure = np.abs(s_e - s).max(axis=0)
        reach = np.ptp(s, axis=0)  # (K,) the coordinate's extent over the window
        overshoot = ok & (departure > OVERSHOOT_LIMIT * max(abs(B - 1), 0.5) * reach)
        if overshoot.any():
            ok = ok & ~overshoot
            reasons[overshoot] = "overshoot"
            F_frames = F_frames.copy()
            F_frames[:, overshoot] = 1.0
            for name in ("a", "b", "lam"):  # the coefficients say F = 1 there too
                if name in coefficients:
                    coefficients[name] = np.where(overshoot, 0.0, coefficients[name])
    # Unchanged coordinates keep their samples exactly (no quadrature rounding).
    s_e[:, ~ok] = s[:, ~ok]
    s_e[-1] = s[-1]  # the displacement is kept by construction; remove rounding

    out = original.copy()
    n = len(t)
    base = original[first:stop, root][:, None] + relative[0][None]
    out[first:stop, points] = base + s_e.reshape(n, len(points), 3)

    factor = np.ones_like(original)
    factor[first:stop, points] = F_frames.reshape(n, len(points), 3)
    fade = np.zeros(n_frames)
    if ok.any() and B != 1.0:
        fade[first:stop] = np.clip(np.median((F_frames[:, ok] - 1) / (B - 1), axis=1), 0.0, 1.0)

    rel_all = original - original[:, root][:, None]
    v_orig = np.gradient(rel_all, frame_time, axis=0) if n_frames > 1 else np.zeros_like(original)
    v_orig[:, root] = 0.0
    v_orig[first:stop, points] = spline(t, 1).reshape(n, len(points), 3)
    v_exag = v_orig.copy()
    v_exag[first:stop, points] *= factor[first:stop, points]

    fallbacks = [{"point": int(points[k // 3]), "axis": _AXES[k % 3], "reason": str(reasons[k])}
                 for k in np.flatnonzero(reasons != "")]
    details = {"T": T, "points": points, "solved": ok.reshape(len(points), 3), **coefficients}
    return ExaggerationResult(
        original=original, positions=out, frame_time=float(frame_time), order=order,
        window=(first, stop), fade=fade, factor=factor, fallbacks=fallbacks,
        velocities_original=v_orig, velocities_exaggerated=v_exag,
        method="smooth" if order.smooth else "paper", details=details)


def segment_lengths(result: ExaggerationResult, body_map) -> dict:
    """Each segment of the group's length over time as a ratio to the original's:
    segment name -> array (F,), exaggerated length / original length (1 where
    the original segment has no length)."""
    group = _group(body_map, result.order.group)
    out = {}
    for name in group.segments:
        segment = body_map.segments[name]
        before = np.linalg.norm(result.original[:, segment.distal] - result.original[:, segment.proximal], axis=-1)
        after = np.linalg.norm(result.positions[:, segment.distal] - result.positions[:, segment.proximal], axis=-1)
        valid = before > 1e-9
        out[name] = np.where(valid, after / np.where(valid, before, 1.0), 1.0)
    return out


def segment_stretch(result: ExaggerationResult, body_map) -> dict:
    """Largest length ratio (exaggerated / original) of each segment of the group."""
    return {name: float(ratio.max()) for name, ratio in segment_lengths(result, body_map).items()}
