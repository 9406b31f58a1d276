"""Camera and export: the ground constraint, the automatic camera beside the
front, side and top views, and the files (BVH, glTF, a standalone HTML page).

Exports go by default to ``exports/`` beside the recordings folder (so, by
default, in the user's data folder, see ``record.default_recordings_dir``), not
into the directory the notebook runs in."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.ui import plots
from workbench.ui.panels.base import Panel, stage
from workbench.ui.panels.exaggerate import trail_points
from workbench.ui.panels.record import default_recordings_dir
from workbench.ui.view3d import SkeletonView

VIEW_SIZE = (360, 270)
MAIN_SIZE = (640, 480)


def grounded_result(state):
    """The session's result with the ground constraint applied (or as it is when off)."""
    result = state.result
    if not state.ground:
        return result, None
    ground = stage("workbench.adaptation.ground")
    fixed = ground.apply_ground_constraint(
        result.positions, result.original, state.body_map, state.clip.skeleton,
        float(state.clip.unit_scale), frame_time=float(result.frame_time))
    return replace(result, positions=fixed.positions), fixed


def lowest_height(positions, unit_scale: float) -> np.ndarray:
    """(F,) the lowest point's height in every frame, metres (y up)."""
    return np.asarray(positions)[..., 1].min(axis=1) * unit_scale


class CameraPanel(Panel):
    key = "camera"
    title = "8. Ground, camera and export"
    explanation = ("The ground constraint keeps supporting feet where they were and every joint above "
                   "the floor; the automatic camera looks across the exaggerated motion so it is seen "
                   "best.<br>Export the result as BVH (any animation tool), glTF (with the mesh) or an "
                   "HTML page that plays without Python.")
    requires = ("workbench.adaptation.ground",)

    def build(self):
        state = self.state
        self.camera_module = stage("workbench.adaptation.camera")
        self.ground = self.bound("ground", widgets.Checkbox(description="ground constraint"))
        self.distance = self.bound("camera_distance", widgets.FloatSlider(
            min=0.5, max=10.0, step=0.1, description="distance (m)", continuous_update=False))
        self.height_figure, self.height_lines = plots.line_plot(
            "Lowest point above the floor", "time (s)", "m", ["before", "after"],
            colors=["#c92a2a", "#2b8a3e"], width=460, height=260)
        self.view = SkeletonView(*MAIN_SIZE, "Automatic camera (orange: before the ground constraint)")
        self.height_cursor = self.view.playhead.add_cursor(self.height_figure)  # the view's playhead
        self.classic = {}
        boxes = []
        for name in ("front", "side", "top"):
            view = self.view.stage.add_view(*VIEW_SIZE)
            self.classic[name] = view
            boxes.append(widgets.VBox([widgets.HTML(f"<b style='font-size:15px'>{name}</b>"), view[2]]))
        self.camera_note = widgets.HTML("" if self.camera_module else
                                        "<i>Automatic camera: not available yet (needs "
                                        "<code>workbench.adaptation.camera</code>).</i>")
        recordings = Path(state.recordings_dir) if state.recordings_dir else default_recordings_dir()
        self.folder = widgets.Text(value=str(recordings.resolve().parent / "exports"), description="folder",
                                   layout={"width": "420px"})
        self.export_buttons = {}
        for kind, label in (("bvh", "BVH"), ("glb", "glTF (.glb)"), ("html", "HTML page")):
            button = widgets.Button(description=f"Export {label}", icon="download")
            button.on_click(lambda _, kind=kind: self.run(self.export, kind))
            self.export_buttons[kind] = button
        self.export_list = widgets.HTML("")
        # What the HTML page shows; the app adds the deformed character's view.
        self.page_views = [self.view.page_widget]  # its play buttons work without a kernel
        self.before_page = []  # called before the page is written (the app: draw the mesh step)
        state.observe(lambda _: self.when_shown(self.update), ["result", "ground"])
        state.observe(lambda _: self.when_shown(self.place_cameras), ["camera_distance"])
        return [widgets.HBox([self.ground, self.distance]), self.camera_note,
                widgets.HBox([self.view.widget, self.height_figure]), widgets.HBox(boxes),
                widgets.HBox([self.folder, *self.export_buttons.values()]), self.export_list]

    def locked_reason(self):
        return None if self.state.result is not None else "exaggerate a clip first"

    def update(self):
        state = self.state
        if state.result is None:
            return None
        result, fixed = grounded_result(state)
        state.grounded = result
        scale = float(state.clip.unit_scale)
        t = np.arange(result.positions.shape[0]) * float(result.frame_time)
        plots.set_lines(self.height_lines, t, np.stack([lowest_height(state.result.positions, scale),
                                                         lowest_height(result.positions, scale)]))
        before = None if fixed is None else np.asarray(state.result.positions) * scale
        self.view.show(np.asarray(result.positions) * scale, float(result.frame_time),
                       state.clip.skeleton.parents, ghost=before,
                       trail_points=trail_points(state.body_map, state.order_group))
        if fixed is not None:
            self.say(f"Ground constraint ({fixed.case}): {fixed.frames_corrected} frames corrected; lowest "
                     f"point {fixed.lowest_before * scale:+.3f} m before, {fixed.lowest_after * scale:+.3f} m after")
        self.place_cameras()
        return result

    def place_cameras(self):
        state = self.state
        if self.camera_module is None or state.grounded is None:
            return None
        result = state.grounded
        scale = float(state.clip.unit_scale)
        window = getattr(result, "window", None)
        # Every camera keeps the whole character of every frame of the window in
        # its picture: a distance too short for that is lengthened.
        placement = self.camera_module.framed(self.camera_module.auto_camera(
            result.positions, float(result.frame_time), state.body_map, state.order_group, window=window,
            distance=state.camera_distance / scale, unit_scale=scale), result.positions, window,
            aspect=MAIN_SIZE[0] / MAIN_SIZE[1])
        state.camera = placement
        shown = placement.in_metres()
        self.view.stage.look(shown.position, shown.target, shown.up, shown.fov_deg)
        views = self.camera_module.classic_views(result.positions, state.body_map, state.order_group,
                                                 window=window, distance=state.camera_distance / scale,
                                                 unit_scale=scale)
        self.classic_placements = {}
        for name, view in self.classic.items():
            p = self.camera_module.framed(views[name], result.positions, window,
                                          aspect=VIEW_SIZE[0] / VIEW_SIZE[1]).in_metres()
            self.classic_placements[name] = p
            self.view.stage.look(p.position, p.target, p.up, p.fov_deg, view=view)
        self.camera_note.value = f"<span style='font-size:15px'>Automatic camera: {placement.how}</span>"
        return placement

    def export(self, kind: str, folder=None):
        """Write the (grounded) result as ``kind`` ("bvh", "glb", "html") in ``folder``."""
        state = self.state
        result = state.grounded if state.grounded is not None else state.result
        if result is None:
            raise ValueError("nothing to export: exaggerate a clip first")
        folder = Path(folder or self.folder.value)
        folder.mkdir(parents=True, exist_ok=True)
        stem = f"{Path(str(state.clip.source)).stem or 'clip'}-{state.order_group}-{time.strftime('%H%M%S')}"
        path = folder / f"{stem}.{kind}"
        if kind == "bvh":
            path = self._export_bvh(result, path)
        elif kind == "glb":
            gltf = stage("workbench.mesh.gltf")
            if gltf is None:
                raise ValueError("glTF export (workbench.mesh.gltf) is not available yet")
            gltf.export_glb(path, result, state.body_map, float(state.clip.unit_scale),
                            expansion=state.expansion, camera=state.camera)
        elif kind == "html":
            from workbench.ui.export import standalone_html

            for prepare in self.before_page:
                prepare()
            standalone_html(widgets.VBox(list(self.page_views)), path,
                            title=f"{stem} (cartoon-motion workbench)")
        else:
            raise ValueError(f"unknown export kind {kind!r}: expected 'bvh', 'glb' or 'html'")
        state.exports = [*state.exports, str(path)]
        self.export_list.value = "<br>".join(f"<code>{p}</code>" for p in state.exports)
        self.say(f"Wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
        return path

    def _export_bvh(self, result, path):
        bvh = stage("workbench.motion.bvh")
        for name in ("save_exaggerated_bvh", "save_positions_bvh"):
            writer = getattr(bvh, name, None)
            if writer is not None:
                return Path(writer(self.state.clip, result.positions, path) or path)
        raise ValueError("BVH export of exaggerated positions (workbench.motion.bvh.save_exaggerated_bvh) "
                         "is not available yet")
