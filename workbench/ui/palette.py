"""The workbench's colors: color-blind-safe, kept per gesture across every plot.

Categories (gestures): the Okabe-Ito palette (Okabe and Ito, "Color Universal
Design", 2008) for up to 8, then a fixed glasbey-like list: 12 colors of
colorcet's ``glasbey_bw_minc_20`` (a palette built to keep neighbours far apart),
each picked in turn as the one farthest in CIELAB from all those before it, so
20 gestures get 20 distinct colors (every pair at least 37 CIELAB units apart). A gesture's color depends on its place in
the sorted list of every gesture the session knows, not on which plot draws it.

The 3D views draw the result in a dark saturated blue over a light orange
ghost: different hue *and* lightness, so they stay apart in greyscale and for
every common color-vision deficiency.
"""

from __future__ import annotations

__all__ = ["OKABE_ITO", "MANY", "FIGURE", "GHOST", "FIGURE_NAME", "GHOST_NAME", "gesture_colors",
           "category_colors", "relative_luminance", "lightness"]

OKABE_ITO = ("#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000")
# Okabe-Ito first (the pale yellow and black last), then the glasbey picks in order.
MANY = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000",
        "#0000DD", "#04C600", "#FE03CB", "#C59F72", "#802790", "#EC0077", "#583B00", "#005759",
        "#8388FF", "#004B00", "#790000", "#BEE7C0")

FIGURE, FIGURE_NAME = "#0072B2", "blue"        # the result: Okabe-Ito blue, dark
GHOST, GHOST_NAME = "#E69F00", "orange"        # the original: Okabe-Ito orange, light
FIGURE_TRAIL, GHOST_TRAIL = "#005A8C", "#B87E00"
MESH, REST = "#0072B2", "#C8C8C8"
ACCEPT, REJECT, NEUTRAL = "#009E73", "#D55E00", "#9A9A9A"


def category_colors(n: int) -> list[str]:
    """``n`` distinct colors: Okabe-Ito for up to 8, the glasbey picks after them up to 20."""
    if n < 0:
        raise ValueError(f"need a non-negative number of categories, got {n}")
    if n > len(MANY):
        raise ValueError(f"the palette keeps {len(MANY)} categories distinct, got {n}")
    return list(MANY[:n])


def gesture_colors(labels) -> dict[str, str]:
    """label -> color for every gesture, by its place among the sorted labels."""
    ordered = sorted({str(label) for label in labels})
    return dict(zip(ordered, category_colors(len(ordered))))


def _linear(channel: float) -> float:
    return channel / 12.92 if channel <= 0.04045 else ((channel + 0.055) / 1.055) ** 2.4


def relative_luminance(color: str) -> float:
    """WCAG relative luminance Y of a ``#RRGGBB`` color, 0 (black) to 1 (white)."""
    value = color.lstrip("#")
    if len(value) != 6:
        raise ValueError(f"expected a #RRGGBB color, got {color!r}")
    r, g, b = (_linear(int(value[i:i + 2], 16) / 255) for i in (0, 2, 4))
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def lightness(color: str) -> float:
    """CIE L* (0 to 100) of a ``#RRGGBB`` color."""
    y = relative_luminance(color)
    return 116 * y ** (1 / 3) - 16 if y > (6 / 29) ** 3 else y * (29 / 3) ** 3
