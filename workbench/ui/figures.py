"""Still pictures for the tutorials: frame strips of a skeleton and curves side by side.

matplotlib figures (``matplotlib.figure.Figure``, no pyplot: nothing global, no
window), drawn the same on every run, so a notebook's stored output shows them
on any viewer, with or without widgets. ``picture(figure)`` turns one into a PNG
for a notebook's output.

- ``frame_strip``: a row of small stills per motion (the original, the
  exaggerated ones) at the same moments, seen from one camera direction, each
  exaggerated figure over the original as a ghost, every cell at one scale;
- ``curves_side_by_side``: a row of plots over the same time axis, the
  exaggeration's window shaded, each plot's legend under it (never on the data).

Why matplotlib: the 3D views and bqplot plots are widgets, which a stored
notebook shows only where widget state is saved and rendered; a PNG shows
everywhere (an HTML export, a rendered notebook on a website, nbval's runs).
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from workbench.ui import palette

__all__ = ["strip_frames", "project", "frame_strip", "curves_side_by_side", "picture", "FONT_SIZE",
           "compare_strip", "exaggeration_curves"]

FONT_SIZE = 13  # points; a 12-inch-wide figure at 100 dpi reads like 16 px text on a projector
GHOST_ALPHA = 0.55


def strip_frames(window, n_frames: int, count: int = 6, lead: int = 0) -> np.ndarray:
    """``count`` frame indices spread evenly from ``lead`` frames before the
    window ``(first, stop)`` to ``lead`` frames after it, within ``[0, n_frames)``."""
    first, stop = (int(v) for v in window)
    low = max(0, first - int(lead))
    high = min(int(n_frames) - 1, stop - 1 + int(lead))
    if high < low or count < 1:
        raise ValueError(f"no frames to show in the window {window} of a {n_frames}-frame clip")
    return np.unique(np.round(np.linspace(low, high, int(count))).astype(int))


def project(points, direction, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """Orthographic picture coordinates of ``points`` (..., 3) seen along
    ``direction`` (from the camera into the scene): (..., 2), x to the picture's
    right and y up."""
    direction = np.asarray(direction, dtype=np.float64)
    direction = direction / np.linalg.norm(direction)
    right = np.cross(direction, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down: any right will do
        right = np.cross(direction, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    upward = np.cross(right, direction)
    points = np.asarray(points, dtype=np.float64)
    return np.stack([points @ right, points @ upward], axis=-1)


def _bones(parents):
    return [(joint, parent) for joint, parent in enumerate(parents) if parent >= 0]


def _draw_pose(axes, pose2d, bones, color, width, alpha=1.0, zorder=2):
    """One pose as one LineCollection of its bones (B, 2, 2): one artist per pose, not per
    bone, which keeps a strip of dozens of poses quick to lay out and draw."""
    joints, parents = (np.array([bone[k] for bone in bones], dtype=int) for k in (0, 1))
    segments = np.stack([pose2d[parents], pose2d[joints]], axis=1)
    axes.add_collection(LineCollection(segments, colors=color, linewidths=width, alpha=alpha,
                                       capstyle="round", zorder=zorder))


def frame_strip(motions: dict, parents, frame_time: float, frames, *, direction=(0.0, 0.0, -1.0),
                ghost=None, trail=None, floor: bool = True, title: str = "",
                cell_inches: float = 2.6) -> Figure:
    """A row of stills per motion at the chosen ``frames``.

    Parameters
    ----------
    motions : dict, name -> (positions (F, J, 3), color)
        The rows, top to bottom (for example the original, then the exaggerated).
    parents : sequence of int, (J,)
        Each joint's parent (-1 for the root): the bones drawn.
    frame_time : float
        Seconds per frame (the column headings give each still's time).
    frames : sequence of int
        The frames shown, left to right (``strip_frames``).
    direction : (3,)
        The camera's direction of view (into the scene), world axes, y up.
    ghost : array (F, J, 3), optional
        Drawn in light orange behind every row but the first (the original).
    trail : int, optional
        A joint whose path over the shown frames is drawn thin in every cell.
    floor : bool
        Draw the floor (y = 0) as a grey line when the camera looks about
        horizontally (then the floor is a line in the picture).
    """
    frames = np.asarray(frames, dtype=int)
    names = list(motions)
    if not names or frames.size == 0:
        raise ValueError("a frame strip needs at least one motion and one frame")
    bones = _bones(parents)
    pictures = {name: project(np.asarray(positions)[frames], direction) for name, (positions, _) in motions.items()}
    ghost2d = None if ghost is None else project(np.asarray(ghost)[frames], direction)
    everything = np.concatenate([p.reshape(-1, 2) for p in pictures.values()]
                                + ([ghost2d.reshape(-1, 2)] if ghost2d is not None else []))
    unit = np.asarray(direction, dtype=np.float64) / np.linalg.norm(direction)
    floor_y = project(np.zeros(3), direction)[1] if floor and abs(unit[1]) < 0.25 else None
    if floor_y is not None:
        everything = np.vstack([everything, [[everything[:, 0].min(), floor_y]]])
    low, high = everything.min(axis=0), everything.max(axis=0)
    # Every cell at one scale, as wide as the motion needs (a standing figure is narrow).
    half = 0.54 * np.maximum(high - low, 1e-9)
    half[0] = max(half[0], 0.35 * half[1])
    center = (low + high) / 2
    cell_width = cell_inches * half[0] / half[1]
    width, height = cell_width * len(frames) + 1.2, cell_inches * len(names) + (0.8 if title else 0.4)
    figure = Figure(figsize=(width, height), dpi=100)
    # A fixed grid, not constrained layout or shared axes: with dozens of cells both cost
    # seconds (every limit set is passed to every shared axes), and every cell gets the
    # same limits below anyway. The picture's tight box takes in the labels outside it.
    grid = figure.subplots(len(names), len(frames), squeeze=False,
                           gridspec_kw={"wspace": 0.04, "hspace": 0.04, "left": 0.9 / width,
                                        "right": 1 - 0.05 / width, "bottom": 0.05 / height,
                                        "top": 1 - (0.75 if title else 0.35) / height})
    for row, name in enumerate(names):
        positions, color = motions[name]
        for column, frame in enumerate(frames):
            axes = grid[row, column]
            if ghost2d is not None and row > 0:
                _draw_pose(axes, ghost2d[column], bones, palette.GHOST, 5.0, GHOST_ALPHA, zorder=1)
            if floor_y is not None:
                axes.axhline(floor_y, color="#999999", linewidth=1.0, zorder=0)
            _draw_pose(axes, pictures[name][column], bones, color, 2.6)
            if trail is not None:
                path = pictures[name][:, int(trail)]
                axes.plot(*path.T, color=color, linewidth=0.8, alpha=0.5, zorder=0)
            axes.set_xlim(center[0] - half[0], center[0] + half[0])
            axes.set_ylim(center[1] - half[1], center[1] + half[1])
            axes.set_aspect("equal")
            axes.set_xticks([])
            axes.set_yticks([])
            for spine in axes.spines.values():
                spine.set_color("#cccccc")
            if row == 0:
                axes.set_title(f"{frame * frame_time:.2f} s", fontsize=FONT_SIZE)
        grid[row, 0].set_ylabel(name, fontsize=FONT_SIZE, color=color)
    if title:
        figure.suptitle(title, fontsize=FONT_SIZE + 2)
    return figure


def curves_side_by_side(times, panels, *, window=None, title: str = "", panel_inches=(4.6, 3.2)) -> Figure:
    """Plots in a row over the same ``times`` (F,), seconds.

    ``panels``: a list of dicts with ``title``, ``ylabel`` and ``lines``, a list of
    ``(label, values (F,), color)``. ``window``: ``(start_s, end_s)`` shaded in
    every plot (the exaggeration's window), or None.
    """
    if not panels:
        raise ValueError("curves_side_by_side needs at least one panel")
    times = np.asarray(times, dtype=np.float64)
    figure = Figure(figsize=(panel_inches[0] * len(panels), panel_inches[1] + 0.9), dpi=100,
                    layout="constrained")
    grid = figure.subplots(1, len(panels), squeeze=False)[0]
    for index, (axes, panel) in enumerate(zip(grid, panels)):
        if window is not None:  # named once, in the first plot's legend
            axes.axvspan(*window, color="#e9ecef", zorder=0, label="the window" if index == 0 else None)
        for label, values, color in panel["lines"]:
            values = np.asarray(values, dtype=np.float64)
            if values.shape != times.shape:
                raise ValueError(f"{panel.get('title', '')!r}: {label!r} has shape {values.shape}, "
                                 f"the times {times.shape}")
            axes.plot(times, values, color=color, linewidth=2.2, label=label)
        axes.set_title(panel.get("title", ""), fontsize=FONT_SIZE + 1)
        axes.set_xlabel("time (s)", fontsize=FONT_SIZE)
        axes.set_ylabel(panel.get("ylabel", ""), fontsize=FONT_SIZE)
        axes.tick_params(labelsize=FONT_SIZE - 1)
        axes.grid(True, color="#eeeeee")
        # Under the plot, in two columns only while the labels are short (never wider than the plot).
        labels = [label for label, _, _ in panel["lines"]]
        columns = 2 if max((len(label) for label in labels), default=0) <= 14 else 1
        axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=columns, fontsize=FONT_SIZE - 1,
                    frameon=False)
    if title:
        figure.suptitle(title, fontsize=FONT_SIZE + 2)
    return figure


def compare_strip(results: dict, parents, frame_time: float, *, direction=(0.0, 0.0, -1.0), trail=None,
                  count: int = 7, lead: int = 3, title: str = "", colors=None) -> Figure:
    """The original motion, then each result of ``results`` (name ->
    ExaggerationResult of the same clip and window) over it as a ghost, at
    ``count`` moments spread over the window (``lead`` frames before and after)."""
    if not results:
        raise ValueError("compare_strip needs at least one result")
    first = next(iter(results.values()))
    # Blue, then reddish purple and green: apart from each other and from the orange ghost.
    colors = list(colors or (palette.FIGURE, palette.MANY[3], palette.MANY[2]))
    frames = strip_frames(first.window, first.original.shape[0], count, lead)
    motions = {"original": (first.original, palette.GHOST_TRAIL)}
    for (name, result), color in zip(results.items(), colors):
        motions[name] = (result.positions, color)
    return frame_strip(motions, parents, frame_time, frames, direction=direction, ghost=first.original,
                       trail=trail, title=title)


def exaggeration_curves(result, body_map, joint: int, frame_time: float, unit_scale: float = 1.0,
                        *, joint_name: str = "hand", title: str = "") -> Figure:
    """Three plots of one exaggeration, side by side: the spacing curve F(t) of
    ``joint`` (x, y, z), its speed before and after (m/s with ``unit_scale``
    meters per file unit), and the group's segment lengths over time (stretch)."""
    from workbench.exaggeration.velocity import segment_lengths
    from workbench.ui.panels.exaggerate import speeds

    axes_colors = palette.category_colors(3)
    speed = [speeds(x, frame_time)[:, joint] * unit_scale for x in (result.original, result.positions)]
    lengths = segment_lengths(result, body_map)
    first, stop = result.window
    window = (float(result.times[first]), float(result.times[stop - 1]))
    panels = [
        {"title": f"Spacing curve F(t) of the {joint_name}", "ylabel": "F (times faster)",
         "lines": [(axis, result.factor[:, joint, i], color)
                   for i, (axis, color) in enumerate(zip("xyz", axes_colors))]},
        {"title": f"Speed of the {joint_name}", "ylabel": "speed (m/s)",
         "lines": [("original", speed[0], palette.GHOST), ("exaggerated", speed[1], palette.FIGURE)]},
        {"title": "Stretch: each segment's length", "ylabel": "times its original length",
         "lines": [(name.replace("_", " "), ratio, color) for (name, ratio), color
                   in zip(lengths.items(), palette.category_colors(len(lengths)))]},
    ]
    return curves_side_by_side(result.times, panels, window=window, title=title)


def picture(figure: Figure, dpi: int = 100):
    """``figure`` as a PNG for a notebook's output (an ``IPython.display.Image``)."""
    from IPython.display import Image

    buffer = io.BytesIO()
    # bbox "tight": the saved picture grows to hold every label, whatever the layout left out.
    figure.savefig(buffer, format="png", dpi=dpi, facecolor="white", bbox_inches="tight", pad_inches=0.15,
                   pil_kwargs={"optimize": True})
    return Image(data=buffer.getvalue(), format="png")
