"""A performance: a clip with a list of timed orders applied (numpy, no widgets).

The paper's user watches the character and, "at any moment", orders an
exaggeration with a gesture. Each order is a ``TimedOrder``: the recognised
gesture, the limb group it selects, its magnitude B and duration (measured
from the gesture), and the clip time at which the press began.

The rule for several orders
---------------------------
Orders are applied one after the other, in the order they were given, each to
the motion as the earlier ones left it. Every exaggeration keeps the positions
at the two ends of its window (velocity curve: s_e(T) = s(T); the smoothed
variant and the Cartoon Animation Filter taper to zero), so the result stays
continuous however orders overlap:

- orders on different limb groups compose (each changes its own group's points);
- overlapping orders on the same group compound: the later one exaggerates the
  already exaggerated motion on the frames both cover.

Removing an order recomputes the ones after it (``Performance`` keeps the
result after each order, so adding one costs one exaggeration and removing
order k costs the orders from k on).

Windows: an order that would run past the clip's end is shortened to end on the
last frame (the loop starts over after it); one left shorter than
``MIN_WINDOW_FRAMES`` frames raises ValueError.

Glossary (shapes): F frames, P points (joints and End Sites).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from workbench.exaggeration.velocity import ExaggerationOrder, ExaggerationResult
from workbench.pipeline.core import check_method, exaggerate_clip, make_order

__all__ = ["TimedOrder", "Performance", "fit_to_clip", "combine_results", "MIN_WINDOW_FRAMES"]

MIN_WINDOW_FRAMES = 4


@dataclass(frozen=True)
class TimedOrder:
    """One order of a performance.

    gesture : the recognised gesture's label
    group : the limb group it exaggerates
    magnitude : B, the peak of F(t)
    start : clip time of the press, seconds
    duration : seconds (the gesture's own duration)
    """

    gesture: str
    group: str
    magnitude: float
    start: float
    duration: float

    def as_exaggeration(self, method: str = "paper") -> ExaggerationOrder:
        return make_order(self.group, self.magnitude, self.start, self.duration, method)


def fit_to_clip(order: TimedOrder, n_frames: int, frame_time: float) -> TimedOrder:
    """``order`` with its window inside the clip [0, (n_frames - 1) frame_time]."""
    end = (int(n_frames) - 1) * float(frame_time)
    if not 0.0 <= order.start <= end:
        raise ValueError(f"order {order.gesture!r} starts at {order.start:.3f} s, outside the clip "
                         f"(0 to {end:.3f} s)")
    if not order.duration > 0:
        raise ValueError(f"order {order.gesture!r}: duration must be positive, got {order.duration}")
    duration = min(float(order.duration), end - float(order.start))
    if duration < MIN_WINDOW_FRAMES * float(frame_time) - 1e-9:
        raise ValueError(f"order {order.gesture!r} at {order.start:.2f} s leaves {duration:.3f} s before "
                         f"the clip ends, fewer than {MIN_WINDOW_FRAMES} frames: perform it earlier")
    return replace(order, duration=duration)


def combine_results(original, results: list) -> ExaggerationResult | None:
    """One ExaggerationResult for a whole performance: the clip as ``original``,
    the last order's positions, ``fade`` the largest over the orders, ``factor``
    the product of the orders' F(t); ``order`` and ``details`` of the last order
    (the mesh swells that order's group). None without orders."""
    if not results:
        return None
    last = results[-1]
    fade = np.max([np.asarray(r.fade, dtype=np.float64) for r in results], axis=0)
    factor = np.prod([np.asarray(r.factor, dtype=np.float64) for r in results], axis=0)
    first = min(r.window[0] for r in results)
    stop = max(r.window[1] for r in results)
    fallbacks = [dict(f, order=i) for i, r in enumerate(results) for f in (r.fallbacks or [])]
    return replace(last, original=np.asarray(original), fade=fade, factor=factor, window=(first, stop),
                   fallbacks=fallbacks, velocities_original=None, velocities_exaggerated=None)


class Performance:
    """A clip and its timed orders, applied by the rule of the module docstring.

    positions : (F, P, 3) the clip, file units; frame_time : seconds per frame
    body_map : the clip's BodyMap; method : "paper", "smooth" or "caf"
    """

    def __init__(self, positions, frame_time: float, body_map, method: str = "paper"):
        self.original = np.asarray(positions, dtype=np.float64)
        if self.original.ndim != 3 or self.original.shape[2] != 3:
            raise ValueError(f"positions must have shape (F, P, 3), got {self.original.shape}")
        self.frame_time = float(frame_time)
        self.body_map = body_map
        self.method = check_method(method)
        self.orders: list[TimedOrder] = []
        self.results: list[ExaggerationResult] = []  # after each order, in order

    @property
    def duration(self) -> float:
        return (self.original.shape[0] - 1) * self.frame_time

    @property
    def positions(self) -> np.ndarray:
        """(F, P, 3) the clip with every order applied."""
        return self.results[-1].positions if self.results else self.original

    def add(self, order: TimedOrder) -> TimedOrder:
        """Apply one more order (fitted to the clip) on top of the others; returns it as applied."""
        order = fit_to_clip(order, self.original.shape[0], self.frame_time)
        result = exaggerate_clip(self.positions, self.frame_time, self.body_map,
                                 order.as_exaggeration(self.method), self.method)
        self.orders.append(order)
        self.results.append(result)
        return order

    def remove(self, index: int) -> TimedOrder:
        """Take order ``index`` out; the orders after it are applied again."""
        if not 0 <= index < len(self.orders):
            raise IndexError(f"no order {index}: the performance has {len(self.orders)}")
        removed = self.orders[index]
        later = self.orders[index + 1:]
        del self.orders[index:], self.results[index:]
        for order in later:
            self.add(order)
        return removed

    def set_method(self, method: str) -> None:
        """Apply every order again with ``method``."""
        self.method = check_method(method)
        orders, self.orders, self.results = self.orders, [], []
        for order in orders:
            self.add(order)

    def clear(self) -> None:
        self.orders, self.results = [], []

    def swellings(self) -> list[tuple]:
        """(group, magnitude B, fade (F,)) of every order, for the mesh: each order
        swells its own group (``workbench.mesh.deform.deform``)."""
        return [(r.order.group, float(r.order.magnitude), np.asarray(r.fade)) for r in self.results]

    def describe(self) -> list[dict]:
        """Every order as JSON values (gesture, group, magnitude, start, duration)."""
        return [{"gesture": o.gesture, "group": o.group, "magnitude": round(float(o.magnitude), 4),
                 "start": round(float(o.start), 4), "duration": round(float(o.duration), 4)}
                for o in self.orders]

    def result(self) -> ExaggerationResult | None:
        """The whole performance as one ExaggerationResult (``combine_results``)."""
        return combine_results(self.original, self.results)
