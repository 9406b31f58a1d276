"""The paper's Figure 8: the deformed limb for a grid of magnitudes B and expansion factors F.

Each cell is the exaggerated limb's mesh at the frame where the exaggeration
peaks, seen from the side it moves across (the horizontal axis along which its
vertices spread most), so the two effects read side by side: along a row F grows
and the swelling grows faster down the limb (MS_i = B + i * F); down a column B
grows and the limb both moves farther and swells more.

``limb_outlines`` is numpy only (it calls the exaggeration and the mesh stages);
``figure8_grid`` draws the cells as small bqplot figures in a grid with the
row and column values as labels.
"""

from __future__ import annotations

from dataclasses import replace

import ipywidgets as widgets
import numpy as np

from workbench.ui import palette, plots

__all__ = ["MAGNITUDES", "EXPANSIONS", "limb_outlines", "figure8_grid"]

MAGNITUDES = (1.5, 2.5, 3.5)
EXPANSIONS = (1.2, 2.2, 3.3)  # the paper's range of F, its ends and middle


def limb_outlines(character, body_map, exaggerate, magnitudes=MAGNITUDES, expansions=EXPANSIONS,
                  unit_scale: float = 1.0) -> dict:
    """(B, F) -> (V, 2) the limb's deformed vertices projected on its plane of motion, metres.

    exaggerate : callable B -> ExaggerationResult (the session's order with magnitude B)

    Also ``"rest"`` -> (V, 2): the undeformed limb in the original pose at the
    same frame, and ``"axes"``: the names of the two picture axes.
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
                points = rest.world_vertices([frame])[0][keep].reshape(-1, 3)
                horizontal = 0 if np.ptp(points[:, 0]) >= np.ptp(points[:, 2]) else 2
                cells["rest"] = points[:, [horizontal, 1]] * unit_scale
            points = deformed.world_vertices([frame])[0][keep].reshape(-1, 3)
            cells[(float(magnitude), float(expansion))] = points[:, [horizontal, 1]] * unit_scale
    cells["axes"] = ("x (m)" if horizontal == 0 else "z (m)", "height (m)")
    return cells


def figure8_grid(cells, magnitudes=MAGNITUDES, expansions=EXPANSIONS, size: int = 230):
    """A grid of small figures: rows B, columns F, the undeformed limb in grey under each."""
    import bqplot as bq

    everything = np.concatenate([v for k, v in cells.items() if k != "axes"])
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
            for points, color, size_px in ((cells["rest"], palette.REST, 6),
                                           (cells[(float(magnitude), float(expansion))], palette.FIGURE, 6)):
                marks.append(bq.Scatter(x=points[:, 0], y=points[:, 1], colors=[color], default_size=size_px,
                                        stroke=None, scales={"x": x_scale, "y": y_scale}))
            children.append(bq.Figure(marks=marks, axes=[], display_toolbar=False, fig_margin={"top": 4, "bottom": 4, "left": 4,
                                                                         "right": 4},
                                      layout={"width": f"{size}px", "height": f"{size}px"}))
    return widgets.GridBox(children, layout={
        "grid_template_columns": f"80px repeat({len(expansions)}, {size}px)", "grid_gap": "4px"})
