"""The paper's Figure 8: the deformed limb for a grid of magnitudes B and expansion factors F.

Each cell is the exaggerated limb's mesh at the frame where the exaggeration
peaks, seen from the side it moves across (the horizontal axis along which its
vertices spread most), so the two effects read side by side: along a row F grows
and the swelling grows faster down the limb (MS_i = B + i * F); down a column B
grows and the limb both moves farther and swells more.

``limb_outlines`` is numpy only (it calls the exaggeration and the mesh stages);
``segment_outlines`` turns each segment's projected vertices into its outline
(the convex hull, scipy); ``figure8_grid`` draws the cells as small bqplot
figures in a grid with the row and column values as labels, each segment a
filled outline. Outlines, not the vertices: a dot per vertex was about 17,000
SVG elements for the nine cells (966 vertices twice in each), which took the
page seconds to draw; an outline is one path per segment and reads as the
limb's silhouette.
"""

from __future__ import annotations

from dataclasses import replace

import ipywidgets as widgets
import numpy as np

from workbench.ui import palette, plots

__all__ = ["MAGNITUDES", "EXPANSIONS", "limb_outlines", "segment_outlines", "figure8_grid"]

MAGNITUDES = (1.5, 2.5, 3.5)
EXPANSIONS = (1.2, 2.2, 3.3)  # the paper's range of F, its ends and middle


def limb_outlines(character, body_map, exaggerate, magnitudes=MAGNITUDES, expansions=EXPANSIONS,
                  unit_scale: float = 1.0) -> dict:
    """(B, F) -> (V, 2) the limb's deformed vertices projected on its plane of motion, metres.

    exaggerate : callable B -> ExaggerationResult (the session's order with magnitude B)

    Also ``"rest"`` -> (V, 2): the undeformed limb in the original pose at the
    same frame, ``"axes"``: the names of the two picture axes, and
    ``"segment_vertices"``: how many of the V vertices each segment has (they
    come segment by segment, the group's segments in the character's order).
    """
    from workbench.mesh.deform import deform

    cells, frame, keep, horizontal = {}, None, None, None
    for magnitude in magnitudes:
        result = exaggerate(float(magnitude))
        if frame is None:
            frame = int(np.argmax(np.asarray(result.fade)))
        for expansion in expansions:
            deformed = deform(character, result, body_map, expansion=float(expansion))
            if keep is None:
                keep = np.asarray(deformed.hierarchy) >= 0
                rest = deform(character, replace(result, positions=result.original,
                                                 fade=np.zeros_like(np.asarray(result.fade))),
                              body_map, expansion=float(expansion))
                per_segment = int(np.asarray(character.vertices).shape[1])
                points = rest.world_vertices([frame])[0][keep].reshape(-1, 3)
                horizontal = 0 if np.ptp(points[:, 0]) >= np.ptp(points[:, 2]) else 2
                cells["rest"] = points[:, [horizontal, 1]] * unit_scale
            points = deformed.world_vertices([frame])[0][keep].reshape(-1, 3)
            cells[(float(magnitude), float(expansion))] = points[:, [horizontal, 1]] * unit_scale
    cells["axes"] = ("x (m)" if horizontal == 0 else "z (m)", "height (m)")
    cells["segment_vertices"] = per_segment
    return cells


def segment_outlines(points, per_segment: int) -> tuple[np.ndarray, np.ndarray]:
    """Each segment's outline, padded to one length for a single Lines mark.

    Parameters
    ----------
    points : array, shape (S * per_segment, 2), the segments' vertices one after another
    per_segment : int, vertices per segment

    Returns
    -------
    x, y : arrays, shape (S, n), each row a closed polygon (the convex hull of
        the segment's points, counter-clockwise, its first point repeated to
        fill the row), n the longest hull plus one
    """
    from scipy.spatial import ConvexHull, QhullError

    points = np.asarray(points, dtype=np.float64)
    if per_segment < 1 or points.ndim != 2 or points.shape[1] != 2 or len(points) % per_segment:
        raise ValueError(f"expected (S * {per_segment}, 2) points, got {points.shape}")
    hulls = []
    for segment in points.reshape(-1, per_segment, 2):
        try:
            hulls.append(segment[ConvexHull(segment).vertices])
        except QhullError:  # a flat segment (all points on a line): its two ends
            ends = segment[[np.argmin(segment @ [1.0, 1.0]), np.argmax(segment @ [1.0, 1.0])]]
            hulls.append(ends)
    length = max(len(hull) for hull in hulls) + 1
    rows = np.stack([np.concatenate([hull, np.repeat(hull[:1], length - len(hull), axis=0)])
                     for hull in hulls])
    return rows[..., 0], rows[..., 1]


def figure8_grid(cells, magnitudes=MAGNITUDES, expansions=EXPANSIONS, size: int = 230):
    """A grid of small figures: rows B, columns F, the undeformed limb in grey under each."""
    import bqplot as bq

    per_segment = int(cells["segment_vertices"])
    everything = np.concatenate([v for k, v in cells.items() if k == "rest" or isinstance(k, tuple)])
    low, high = everything.min(axis=0), everything.max(axis=0)
    middle, half = (low + high) / 2, (high - low).max() / 2 * 1.08
    header = [widgets.HTML("")] + [
        widgets.HTML(f"<div style='font-size:17px;text-align:center'><b>F = {f:g}</b></div>")
        for f in expansions]
    children = list(header)
    for magnitude in magnitudes:
        children.append(widgets.HTML(f"<div style='font-size:17px;padding-top:{size // 2 - 12}px'>"
                                     f"<b>B = {magnitude:g}</b></div>"))
        for expansion in expansions:
            x_scale = bq.LinearScale(min=float(middle[0] - half), max=float(middle[0] + half))
            y_scale = bq.LinearScale(min=float(middle[1] - half), max=float(middle[1] + half))
            marks = []
            for points, color in ((cells["rest"], palette.REST),
                                  (cells[(float(magnitude), float(expansion))], palette.FIGURE)):
                x, y = segment_outlines(points, per_segment)
                marks.append(bq.Lines(x=x, y=y, colors=[color] * len(x), fill_colors=[color] * len(x),
                                      fill="inside", fill_opacities=[0.85] * len(x), stroke_width=1.5,
                                      scales={"x": x_scale, "y": y_scale}))
            children.append(bq.Figure(marks=marks, axes=[], display_toolbar=False, fig_margin={"top": 4, "bottom": 4, "left": 4,
                                                                         "right": 4},
                                      layout={"width": f"{size}px", "height": f"{size}px"}))
    return widgets.GridBox(children, layout={
        "grid_template_columns": f"80px repeat({len(expansions)}, {size}px)", "grid_gap": "4px"})
