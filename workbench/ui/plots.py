"""The 2-D plots of the workbench, as bqplot widgets that update in place.

Why bqplot: its marks are widgets whose ``x``/``y``/``color`` arrays are traits,
so a plot is updated by assigning new arrays (binary buffers, only the changed
trait goes to the browser) — the live accelerometer trace and the growing
log-likelihood curve stay cheap, and a test can read the arrays back without a
browser. ipympl would redraw a whole matplotlib canvas as an image per update
and needs a matplotlib backend in the kernel. Fonts are set large (16-20 px) so
the plots read on a projector.
"""

from __future__ import annotations

import warnings

import numpy as np

with warnings.catch_warnings():
    # bqscales 0.3 declares a trait the pre-4.1 way; traitlets warns once, at import.
    warnings.filterwarnings("ignore", message="metadata .* was set from the constructor",
                            category=DeprecationWarning)
    import bqplot as bq

__all__ = ["FONT", "line_plot", "bar_plot", "scatter_plot", "matrix_plot", "set_lines", "set_matrix",
           "span_marks", "set_spans"]

FONT = {"title": {"font-size": "20px"}, "tick": {"font-size": "15px"}, "legend": {"font-size": "15px"}}
PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf"]


def _figure(marks, axes, title, width=520, height=300, legend=False):
    return bq.Figure(marks=marks, axes=axes, title=title, title_style=FONT["title"],
                     legend_text=FONT["legend"] if legend else {},
                     fig_margin={"top": 50, "bottom": 55, "left": 70, "right": 20},
                     layout={"width": f"{width}px", "height": f"{height}px"})


def _axes(x_scale, y_scale, x_label, y_label, **x_options):
    return [bq.Axis(scale=x_scale, label=x_label, tick_style=FONT["tick"], label_offset="40px", **x_options),
            bq.Axis(scale=y_scale, label=y_label, orientation="vertical", tick_style=FONT["tick"],
                    label_offset="-50px")]


def line_plot(title, x_label, y_label, labels, *, colors=None, width=520, height=300, y_range=None):
    """A figure with one Lines mark drawing ``len(labels)`` lines; returns (figure, lines)."""
    x_scale = bq.LinearScale()
    y_scale = bq.LinearScale() if y_range is None else bq.LinearScale(min=y_range[0], max=y_range[1])
    lines = bq.Lines(x=np.zeros(0), y=np.zeros((len(labels), 0)), scales={"x": x_scale, "y": y_scale},
                     labels=list(labels), colors=list(colors or PALETTE[:len(labels)]),
                     display_legend=len(labels) > 1, stroke_width=2.5)
    return _figure([lines], _axes(x_scale, y_scale, x_label, y_label), title, width, height,
                   legend=len(labels) > 1), lines


def set_lines(lines, x, ys, labels=None, colors=None):
    """Replace a Lines mark's data in one message. ``x`` (n,) or (L, n), ``ys`` (L, n)."""
    with lines.hold_sync():
        if labels is not None:
            lines.labels = list(labels)
            lines.display_legend = len(labels) > 1
        if colors is not None:
            lines.colors = list(colors)
        lines.x = np.asarray(x, dtype=np.float64)
        lines.y = np.atleast_2d(np.asarray(ys, dtype=np.float64))


def bar_plot(title, y_label, *, width=520, height=300):
    """A figure with one Bars mark (categorical x); returns (figure, bars)."""
    x_scale, y_scale = bq.OrdinalScale(), bq.LinearScale()
    bars = bq.Bars(x=[], y=np.zeros(0), scales={"x": x_scale, "y": y_scale}, colors=[PALETTE[0]],
                   padding=0.2)
    return _figure([bars], _axes(x_scale, y_scale, "", y_label, tick_rotate=-30), title, width, height), bars


def scatter_plot(title, x_label, y_label, *, width=420, height=340):
    """A figure with one Scatter mark coloured by category; returns (figure, scatter)."""
    x_scale, y_scale = bq.LinearScale(), bq.LinearScale()
    colour_scale = bq.OrdinalColorScale(colors=PALETTE)
    scatter = bq.Scatter(x=np.zeros(0), y=np.zeros(0), color=np.zeros(0, dtype=np.int64),
                         scales={"x": x_scale, "y": y_scale, "color": colour_scale},
                         default_size=40, stroke="white")
    return _figure([scatter], _axes(x_scale, y_scale, x_label, y_label), title, width, height), scatter


def matrix_plot(title, *, width=420, height=380):
    """A confusion-matrix heat map with counts; returns (figure, heatmap)."""
    x_scale, y_scale = bq.OrdinalScale(), bq.OrdinalScale(reverse=True)
    colour_scale = bq.ColorScale(scheme="Blues", min=0)
    # bqplot squeezes the colour array, so a 1 x 1 grid cannot be drawn: the
    # heat map starts as an empty 2 x 2 grid and set_matrix() fills it.
    heatmap = bq.GridHeatMap(color=np.zeros((2, 2)), row=["", " "], column=["", " "], display_format=".0f",
                             font_style={"font-size": "15px"},
                             scales={"row": y_scale, "column": x_scale, "color": colour_scale})
    axes = [bq.Axis(scale=x_scale, label="recognised as", tick_style=FONT["tick"], tick_rotate=-30,
                    label_offset="45px"),
            bq.Axis(scale=y_scale, label="performed", orientation="vertical", tick_style=FONT["tick"],
                    label_offset="-70px")]
    figure = _figure([heatmap], axes, title, width, height)
    figure.fig_margin = {"top": 50, "bottom": 90, "left": 110, "right": 20}
    return figure, heatmap


def set_matrix(heatmap, labels, matrix):
    """Show an (L, L) count matrix with L >= 2 labels in one message."""
    matrix = np.asarray(matrix, dtype=np.float64)
    labels = [str(label) for label in labels]
    if matrix.shape != (len(labels), len(labels)) or len(labels) < 2:
        raise ValueError(f"need an (L, L) matrix with L >= 2 labels, got {matrix.shape} for {len(labels)}")
    # Cross-validated traits (row and column against color): validate together.
    with heatmap.hold_sync(), heatmap.hold_trait_notifications():
        heatmap.color = matrix
        heatmap.row = labels
        heatmap.column = labels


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
