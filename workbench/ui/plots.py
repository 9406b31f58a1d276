"""The 2-D plots of the workbench, as bqplot widgets that update in place.

A plot is updated by assigning new arrays to its marks (only the changed trait
goes to the browser), and a test can read the arrays back without a browser
(why bqplot: docs/design.md). Fonts are set large (16-20 px) so the plots read
on a projector.
"""

from __future__ import annotations

import html
import warnings

import ipywidgets as widgets
import numpy as np

from workbench.ui import palette

with warnings.catch_warnings():
    # bqscales 0.3 declares a trait the pre-4.1 way; traitlets warns once, at import.
    warnings.filterwarnings("ignore", message="metadata .* was set from the constructor",
                            category=DeprecationWarning)
    import bqplot as bq

__all__ = ["FONT", "STYLE", "line_plot", "bar_plot", "scatter_plot", "matrix_plot", "probability_plot",
           "set_lines", "set_matrix", "set_probabilities", "boxed", "legend_html", "span_marks", "set_spans",
           "round_ticks"]

# Read from the back of a room at 1280 x 800: 16 px text, 20 px titles.
FONT = {"title": {"font-size": "20px"}, "tick": {"font-size": "16px"}, "legend": {"font-size": "16px"}}
# bqplot has no trait for the axis label's size: a style sheet sets it (and the
# tick text, whose trait some bqplot versions apply late). Shown once by the app
# and with every legend.
STYLE = ("<style>.bqplot text.axislabel, .bqplot .axislabel {font-size: 16px !important; fill: #222;}"
         " .bqplot .tick text {font-size: 16px;}</style>")
PALETTE = list(palette.MANY)
LEGEND_WIDTH = 170


def legend_html(labels, colors) -> str:
    """An HTML legend: one coloured line and its label per row (beside a figure, never on its data)."""
    rows = "".join(
        f"<div style='display:flex;align-items:center;gap:8px;margin:2px 0'>"
        f"<span style='display:inline-block;width:22px;height:5px;background:{html.escape(str(c))}'></span>"
        f"<span>{html.escape(str(label))}</span></div>" for label, c in zip(labels, colors))
    return f"{STYLE}<div style='font-size:16px;line-height:1.3;color:#222'>{rows}</div>"


def _figure(marks, axes, title, width=520, height=300, right=20, left=75):
    # No pan/zoom toolbar: it appears over the title on hover, and the plots need none.
    return bq.Figure(marks=marks, axes=axes, title=title, title_style=FONT["title"],
                     display_toolbar=False, fig_margin={"top": 45, "bottom": 62, "left": left, "right": right},
                     layout={"width": f"{width}px", "height": f"{height}px"})


TICK_FORMAT = ".3~g"  # d3-format: 3 significant digits, trailing zeros dropped


def _axes(x_scale, y_scale, x_label, y_label, **x_options):
    # Labels outside the tick labels: below the x ticks, left of the y ticks. An explicit
    # tick format: bqplot's guessed one breaks ("invalid format") while a scale has no data.
    x_options.setdefault("tick_format", TICK_FORMAT)
    return [bq.Axis(scale=x_scale, label=x_label, tick_style=FONT["tick"], label_offset="44px",
                    num_ticks=6, **x_options),
            bq.Axis(scale=y_scale, label=y_label, orientation="vertical", tick_style=FONT["tick"],
                    label_offset="58px", num_ticks=5, tick_format=TICK_FORMAT)]


def line_plot(title, x_label, y_label, labels, *, colors=None, width=520, height=300, y_range=None):
    """A figure with one Lines mark drawing ``len(labels)`` lines; returns (figure, lines).

    The legend is HTML beside the figure (``figure.legend``; ``boxed(figure)``
    is the pair), never drawn over the data, and only for two lines or more.
    """
    x_scale = bq.LinearScale()
    y_scale = bq.LinearScale() if y_range is None else bq.LinearScale(min=y_range[0], max=y_range[1])
    colors = list(colors or palette.category_colors(len(labels)))
    lines = bq.Lines(x=np.zeros(0), y=np.zeros((len(labels), 0)), scales={"x": x_scale, "y": y_scale},
                     labels=list(labels), colors=colors, display_legend=False, stroke_width=3)
    figure = _figure([lines], _axes(x_scale, y_scale, x_label, y_label), title, width, height)
    figure.legend = widgets.HTML("", layout={"width": f"{LEGEND_WIDTH}px"})
    lines.legend, lines.figure = figure.legend, figure
    _show_legend(lines)
    return figure, lines


def _show_legend(lines):
    legend = getattr(lines, "legend", None)
    if legend is not None:
        labels = list(lines.labels)
        has_data = np.asarray(lines.y).size > 0
        shown = len(labels) > 1 and has_data  # no legend before there is data
        legend.value = legend_html(labels, list(lines.colors)[:len(labels)]) if shown else STYLE
    figure = getattr(lines, "figure", None)
    if figure is not None:  # empty axes with made-up ticks would look like a result
        for axis in figure.axes:
            if axis.visible != has_data:
                axis.visible = has_data


def nice_ticks(low: float, high: float, count: int = 5) -> np.ndarray:
    """At most about ``count`` round tick values (steps of 1, 2, 2.5 or 5 times a power
    of ten) within [low, high]. bqplot's own ``num_ticks`` spreads ticks evenly from the
    data's minimum to its maximum, which prints values such as 0.00632 and -0.0171."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return np.zeros(0)
    if high <= low:
        return np.array([float(low)])
    power = 10.0 ** np.floor(np.log10((high - low) / max(int(count), 2)))
    for step in (m * power * scale for scale in (1.0, 10.0, 100.0) for m in (1.0, 2.0, 2.5, 5.0)):
        # the finest round step that gives at most ``count`` ticks
        first = np.ceil(low / step - 1e-9) * step
        n = int(np.floor((high - first) / step + 1e-9)) + 1
        if n <= count:
            break
    ticks = first + step * np.arange(max(n, 1))
    return np.round(ticks / step) * step + 0.0  # exact multiples of the step; no -0


def _data_range(values, scale) -> tuple[float, float]:
    """The range an axis shows: the scale's fixed bounds where set, else the data's."""
    values = np.asarray(values, dtype=np.float64)
    finite = values[np.isfinite(values)]
    low = scale.min if scale.min is not None else (finite.min() if finite.size else np.nan)
    high = scale.max if scale.max is not None else (finite.max() if finite.size else np.nan)
    return float(low), float(high)


def round_ticks(figure, mark) -> None:
    """Round tick values (``nice_ticks``) on the figure's x and y axes for the data
    ``mark`` (a Lines, Scatter or Bars mark of it) holds; nothing while it holds none.
    An x axis of categories (bars) keeps its labels."""
    if np.asarray(mark.y).size == 0:
        return
    x_axis, y_axis = figure.axes[:2]
    if not isinstance(mark.scales["x"], bq.OrdinalScale):
        x_axis.tick_values = nice_ticks(*_data_range(mark.x, mark.scales["x"]), 6)
    low, high = _data_range(mark.y, mark.scales["y"])
    if isinstance(mark, bq.Bars):  # bars stand on 0
        low, high = min(low, 0.0), max(high, 0.0)
    y_axis.tick_values = nice_ticks(low, high, 5)


def _round_ticks(lines) -> None:
    figure = getattr(lines, "figure", None)
    if figure is not None:
        round_ticks(figure, lines)


def boxed(figure):
    """The figure with its legend beside it (the figure alone when it has none)."""
    legend = getattr(figure, "legend", None)
    if legend is None:
        return figure
    return widgets.HBox([figure, legend], layout={"align_items": "center"})


def set_lines(lines, x, ys, labels=None, colors=None):
    """Replace a Lines mark's data in one message. ``x`` (n,) or (L, n), ``ys`` (L, n)."""
    with lines.hold_sync():
        if labels is not None:
            lines.labels = list(labels)
        if colors is not None:
            lines.colors = list(colors)
        lines.x = np.asarray(x, dtype=np.float64)
        lines.y = np.atleast_2d(np.asarray(ys, dtype=np.float64))
    _show_legend(lines)
    _round_ticks(lines)


def bar_plot(title, y_label, *, width=520, height=300):
    """A figure with one Bars mark (categorical x); returns (figure, bars)."""
    x_scale, y_scale = bq.OrdinalScale(), bq.LinearScale()
    bars = bq.Bars(x=[], y=np.zeros(0), scales={"x": x_scale, "y": y_scale}, colors=[PALETTE[0]],
                   padding=0.2)
    # the categories' own names under the bars (a number format would print them as NaN)
    return _figure([bars], _axes(x_scale, y_scale, "", y_label, tick_format=None), title, width, height), bars


def scatter_plot(title, x_label, y_label, *, width=420, height=340):
    """A figure with one Scatter mark coloured by category; returns (figure, scatter).
    Give ``scatter.scales["color"].colors`` the categories' colors (``palette.gesture_colors``)."""
    x_scale, y_scale = bq.LinearScale(), bq.LinearScale()
    color_scale = bq.OrdinalColorScale(colors=PALETTE)
    scatter = bq.Scatter(x=np.zeros(0), y=np.zeros(0), color=np.zeros(0, dtype=np.int64),
                         scales={"x": x_scale, "y": y_scale, "color": color_scale},
                         default_size=40, stroke="white")
    figure = _figure([scatter], _axes(x_scale, y_scale, x_label, y_label), title, width, height)
    figure.legend = widgets.HTML(STYLE, layout={"width": f"{LEGEND_WIDTH}px"})
    return figure, scatter


def matrix_plot(title, *, width=600, height=600):
    """A confusion-matrix heat map with counts and a color key; returns (figure, heatmap).

    Nothing is drawn until ``set_matrix`` gives it a matrix: an empty grid of
    zeros would read as a result.
    """
    x_scale, y_scale = bq.OrdinalScale(), bq.OrdinalScale(reverse=True)
    color_scale = bq.ColorScale(scheme="Blues", min=0)
    # bqplot squeezes the color array, so a 1 x 1 grid cannot be drawn: the
    # heat map starts as a hidden 2 x 2 grid and set_matrix() fills and shows it.
    heatmap = bq.GridHeatMap(color=np.zeros((2, 2)), row=["", " "], column=["", " "], display_format=".0f",
                             font_style={"font-size": "16px"}, visible=False,
                             scales={"row": y_scale, "column": x_scale, "color": color_scale})
    # Column labels turned upright: at 16 px they never run into each other. Anchored at
    # their end, they hang below the grid (centred, as the axis draws them, half of each
    # label would lie under the grid's cells).
    column_ticks = {**FONT["tick"], "text-anchor": "end"}
    axes = [bq.Axis(scale=x_scale, label="recognized as", tick_style=column_ticks, tick_rotate=-90,
                    label_offset="80px", visible=False),
            bq.Axis(scale=y_scale, label="performed", orientation="vertical", tick_style=FONT["tick"],
                    label_offset="120px", visible=False),
            bq.ColorAxis(scale=color_scale, orientation="vertical", side="right", label="count",
                         tick_style=FONT["tick"], tick_format="d", num_ticks=4, visible=False)]
    figure = _figure([heatmap], axes, title, width, height)
    figure.fig_margin = {"top": 45, "bottom": 110, "left": 140, "right": 90}
    return figure, heatmap


def set_matrix(heatmap, labels, matrix, figure=None):
    """Show an (L, L) count matrix with L >= 2 labels in one message (and, with
    ``figure``, its axes and key, the margins made room for the longest label)."""
    matrix = np.asarray(matrix, dtype=np.float64)
    labels = [str(label) for label in labels]
    if matrix.shape != (len(labels), len(labels)) or len(labels) < 2:
        raise ValueError(f"need an (L, L) matrix with L >= 2 labels, got {matrix.shape} for {len(labels)}")
    # Cross-validated traits (row and column against color): validate together.
    with heatmap.hold_sync(), heatmap.hold_trait_notifications():
        heatmap.color = matrix
        heatmap.row = labels
        heatmap.column = labels
        heatmap.visible = True
    if figure is not None:
        longest = max(len(label) for label in labels)
        with figure.hold_sync():
            # 16 px text is about 9.5 px per character; the column labels stand upright
            figure.fig_margin = {"top": 45, "bottom": int(45 + 9.5 * longest), "left": int(40 + 9.5 * longest),
                                 "right": 90}
            for axis in figure.axes:
                axis.visible = True
            figure.axes[0].label_offset = f"{int(25 + 9.5 * longest)}px"
            figure.axes[1].label_offset = f"{int(20 + 9.5 * longest)}px"


def probability_plot(title="How sure the recognizer is", *, width=560, height=340):
    """Horizontal bars of each gesture's probability (0 to 1), winner on top,
    with the rejection threshold as a dashed line; returns (figure, bars, threshold line)."""
    x_scale, y_scale = bq.LinearScale(min=0.0, max=1.0), bq.OrdinalScale(reverse=True)
    bars = bq.Bars(x=[], y=np.zeros(0), scales={"x": y_scale, "y": x_scale}, orientation="horizontal",
                   colors=[palette.NEUTRAL], padding=0.25)
    threshold = bq.Lines(x=[0.5, 0.5], y=[0.0, 1.0], scales={"x": x_scale, "y": bq.LinearScale(min=0, max=1)},
                         colors=["#222222"], line_style="dashed", stroke_width=2, visible=False)
    axes = [bq.Axis(scale=x_scale, label="probability", tick_style=FONT["tick"], label_offset="44px",
                    tick_format=".0%", num_ticks=5),
            bq.Axis(scale=y_scale, orientation="vertical", tick_style=FONT["tick"])]
    figure = _figure([bars, threshold], axes, title, width, height, right=30, left=150)
    return figure, bars, threshold


def set_probabilities(bars, threshold, probabilities: dict, colors: dict, winner=None, limit=None):
    """Draw ``probabilities`` (label -> 0..1), largest first (on top); the winner in
    its gesture color, the others gray; ``limit`` (0..1 or None) as the threshold line."""
    ordered = sorted(probabilities, key=lambda label: -probabilities[label])
    with bars.hold_sync():
        bars.x = ordered
        bars.y = np.array([probabilities[label] for label in ordered], dtype=np.float64)
        bars.colors = [colors.get(label, palette.NEUTRAL) if label == winner else palette.NEUTRAL
                       for label in ordered]
    with threshold.hold_sync():
        threshold.visible = limit is not None
        if limit is not None:
            threshold.x = [float(limit), float(limit)]


def span_marks(lines, label: str, color: str = "#c92a2a"):
    """A Lines mark on the scales of ``lines`` that draws time spans as thick bars
    on y = 0 (``set_spans``); add it to the figure's marks."""
    return bq.Lines(x=np.zeros((1, 2)), y=np.zeros((1, 2)), scales=lines.scales, colors=[color],
                    labels=[label], stroke_width=8, opacities=[0.0], display_legend=False)


def set_spans(marks, spans):
    """Show ``spans`` [[start, end], ...] (x units) as bars on y = 0; none hides the mark."""
    spans = np.asarray(spans, dtype=np.float64).reshape(-1, 2)
    with marks.hold_sync():
        if len(spans):
            marks.x = spans
            marks.y = np.zeros_like(spans)
            marks.colors = [marks.colors[0]] * len(spans)
            marks.opacities = [0.85] * len(spans)
        else:
            marks.x = np.zeros((1, 2))
            marks.y = np.zeros((1, 2))
            marks.opacities = [0.0]
