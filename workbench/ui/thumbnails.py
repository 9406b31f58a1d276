"""Small still pictures of a recording for lists: its three axes as an SVG sparkline.

A list of recordings shows one per row; an SVG string in an HTML widget costs
one message per row, where a plot widget per row would cost a figure each.
Nothing here imports a widget library.
"""

from __future__ import annotations

import html

import numpy as np

from workbench.ui import palette

__all__ = ["AXIS_COLORS", "sparkline_points", "sparkline_svg"]

AXIS_COLORS = tuple(palette.category_colors(3))  # x, y, z: the live plot's colors


def sparkline_points(t, values, width: float, height: float, pad: float = 2.0) -> list[str]:
    """The polyline ``points`` attribute of each row of ``values`` (L, n) over
    ``t`` (n,), scaled together into a ``width`` x ``height`` box (y up)."""
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    values = np.atleast_2d(np.asarray(values, dtype=np.float64))
    if values.shape[1] != t.shape[0]:
        raise ValueError(f"values must have shape (L, {t.shape[0]}), got {values.shape}")
    if t.size == 0:
        return ["" for _ in values]
    span_t = float(t[-1] - t[0]) or 1.0
    low, high = float(values.min()), float(values.max())
    span_v = (high - low) or 1.0
    xs = pad + (t - t[0]) / span_t * (width - 2 * pad)
    # At most one point per pixel column keeps the string short.
    step = max(1, int(t.size // max(width, 1)))
    rows = []
    for row in values:
        ys = pad + (1.0 - (row - low) / span_v) * (height - 2 * pad)
        rows.append(" ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs[::step], ys[::step])))
    return rows


def sparkline_svg(t, accel, width: int = 180, height: int = 48, title: str = "") -> str:
    """An inline SVG of ``accel`` (n, 3), in g, over ``t`` (n,) seconds: x, y, z
    in ``AXIS_COLORS``, on a light box; ``title`` becomes its tooltip."""
    accel = np.asarray(accel, dtype=np.float64)
    if accel.ndim != 2 or accel.shape[1] != 3:
        raise ValueError(f"accel must have shape (n, 3), got {accel.shape}")
    lines = "".join(
        f"<polyline fill='none' stroke='{color}' stroke-width='1.5' points='{points}'/>"
        for color, points in zip(AXIS_COLORS, sparkline_points(t, accel.T, width, height)))
    tooltip = f"<title>{html.escape(title)}</title>" if title else ""
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"viewBox='0 0 {width} {height}' role='img' style='background:#f8f9fa;"
            f"border:1px solid #ccc'>{tooltip}{lines}</svg>")
