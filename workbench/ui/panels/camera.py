"""Camera and export: the ground constraint, the automatic camera beside the
front, side and top views, and the files (BVH, glTF, a standalone HTML page).

The ground constraint itself runs in the pipeline with the exaggeration (the
Exaggerate step reruns when the checkbox changes), so ``state.result`` is
already the final, corrected result; this step shows it against
``state.exaggerated`` (before the correction), places the camera on it and
exports it.

Exports go by default to ``exports/`` beside the recordings folder (so, by
default, in the user's data folder, see ``workbench.storage.default_recordings_dir``), not
into the directory the notebook runs in."""

from __future__ import annotations

import html
import time
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.adaptation.camera import framed
from workbench.pipeline import core as pipeline
from workbench.storage import default_recordings_dir
from workbench.ui import palette, plots
from workbench.ui.export import assets_missing
from workbench.ui.panels.base import Panel
from workbench.ui.panels.exaggerate import peak_time, session_clip, trail_points
from workbench.ui.view3d import SkeletonView

VIEW_SIZE = (360, 270)
MAIN_SIZE = (640, 480)


def lowest_height(positions, unit_scale: float) -> np.ndarray:
    """(F,) the lowest point's height in every frame, meters (y up)."""
    return np.asarray(positions)[..., 1].min(axis=1) * unit_scale


def ground_summary(fixed, scale: float) -> str:
    """The ground step's two corrections in plain words."""
    under = int(fixed.penetrating_before)
    if fixed.frames_corrected == 0:
        return ("Nothing to correct: the feet stay where they were planted and nothing goes under the floor. "
                "Exaggerate a leg (for example the walk's right leg) to see the ground step work.")
    before = -fixed.lowest_before * scale * 100
    sink = (f"in {under} frames a foot went {before:.1f} cm under the floor and is lifted back"
            if under else "no point went under the floor")
    return (f"{fixed.frames_corrected} frames corrected: supporting feet are kept where they were planted, "
            f"and {sink}.")


def camera_summary(how: str) -> str:
    """What the automatic camera did, plain words first, then the method's own terms."""
    if how.startswith("fallback"):
        plain = ("The limb barely moves in the window, so the camera looks from the front: choose another "
                 "window or limb to let it find a better view.")
    elif how.startswith("principal"):
        plain = "The camera looks straight at the plane the limb swings back and forth in."
    else:
        plain = "The camera looks straight at the plane the limb sweeps through."
    return (f"<div style='font-size:16px'>{plain} All cameras keep the whole character in view.</div>"
            f"<div style='font-size:14px;color:#666'>Method: {html.escape(how)}</div>")


class CameraPanel(Panel):
    key = "camera"
    title = "8. Ground, camera and export"
    explanation = ("The ground step keeps a planted foot where it was and every joint above the floor; "
                   "the automatic camera stages the shot, looking across the motion.<br>"
                   "Export as BVH (any animation tool), glTF (with the mesh) or an HTML page.")

    def build(self):
        state = self.state
        self.ground = self.bound("ground", widgets.Checkbox(description="ground constraint"))
        self.distance = self.bound("camera_distance", widgets.FloatSlider(
            min=0.5, max=10.0, step=0.1, description="distance (m)", continuous_update=False))
        self.weighted = self.bound("camera_weighted", widgets.Checkbox(description="size-weighted"))
        self.side = self.bound("camera_side", widgets.ToggleButtons(
            options=(("Side the character faces", "facing"), ("Paper: D = -S/|S|", "paper")),
            style={"button_width": "190px"}, tooltips=(
                "the camera on the side of the motion plane the character faces",
                "the paper's view direction as the sum of the normals gives it")))
        self.height_figure, self.height_lines = plots.line_plot(
            "Lowest point above the floor", "time (s)", "height (m)", ["before", "after"],
            colors=[palette.GHOST, palette.FIGURE], width=480, height=300)
        self.view = SkeletonView(*MAIN_SIZE, "")
        self.view.stage.title.layout.display = "none"  # the caption is beside the view
        self.height_cursor = self.view.playhead.add_cursor(self.height_figure)  # the view's playhead
        caption = widgets.HTML(
            f"<div style='font-size:16px;line-height:1.4'><b>The automatic camera</b><br>"
            f"<b style='color:{palette.FIGURE}'>{palette.FIGURE_NAME}</b>: after the ground step<br>"
            f"<b style='color:{palette.GHOST_TRAIL}'>{palette.GHOST_NAME}</b>: before it</div>")
        self.classic = {}
        boxes = []
        for name in ("front", "side", "top"):
            view = self.view.stage.add_view(*VIEW_SIZE)
            self.classic[name] = view
            boxes.append(widgets.VBox([widgets.HTML(f"<b style='font-size:15px'>{name}</b>"), view[2]]))
        self.camera_note = widgets.HTML("")
        recordings = Path(state.recordings_dir) if state.recordings_dir else default_recordings_dir()
        self.folder = widgets.Text(value=str(recordings.resolve().parent / "exports"), description="folder",
                                   layout={"width": "420px"})
        self.export_buttons = {}
        for kind, label in (("bvh", "BVH"), ("glb", "glTF (.glb)"), ("html", "HTML page")):
            button = widgets.Button(description=f"Export {label}", icon="download")
            button.on_click(lambda _, kind=kind: self.run(self.export, kind))
            self.export_buttons[kind] = button
        # Said beside the button when the offline page's scripts are not installed.
        missing = assets_missing()
        self.export_buttons["html"].disabled = missing is not None
        self.html_note = widgets.HTML("" if missing is None else
                                      f"<span style='font-size:15px'>{html.escape(missing)}</span>",
                                      layout={"max_width": "420px"})
        self.export_list = widgets.HTML("")
        # What the HTML page shows; the app adds the deformed character's view.
        self.page_views = [self.view.page_widget]  # its play buttons work without a kernel
        self.before_page = []  # called before the page is written (the app: draw the mesh step)
        state.observe(lambda _: self.when_shown(self.update), ["result"])
        state.observe(lambda _: self.when_shown(self.place_cameras), ["camera_distance", "camera_weighted",
                                                                       "camera_side"])
        self.side.style.button_width = "200px"
        settings = widgets.VBox([caption, self.ground, self.distance, self.weighted, self.side, self.camera_note],
                                layout={"width": "420px"})
        return [widgets.HBox([self.view.widget, settings], layout={"flex_flow": "row wrap"}),
                widgets.HBox(boxes, layout={"flex_flow": "row wrap"}), plots.boxed(self.height_figure),
                widgets.HBox([self.folder, *self.export_buttons.values(), self.html_note],
                             layout={"flex_flow": "row wrap"}), self.export_list]

    def locked_reason(self):
        return None if self.state.result is not None else "exaggerate a clip first"

    def update(self):
        state = self.state
        if state.result is None:
            return None
        result, fixed = state.result, state.ground_result
        before = state.exaggerated if state.exaggerated is not None else result
        scale = float(state.clip.unit_scale)
        t = np.arange(result.positions.shape[0]) * float(result.frame_time)
        plots.set_lines(self.height_lines, t, np.stack([lowest_height(before.positions, scale),
                                                         lowest_height(result.positions, scale)]))
        before = None if fixed is None else np.asarray(before.positions) * scale
        self.view.show(np.asarray(result.positions) * scale, float(result.frame_time),
                       state.clip.skeleton.parents, ghost=before,
                       trail_points=trail_points(state.body_map, state.order_group), window=result.window,
                       still_time=peak_time(result))
        if fixed is not None:
            self.say(ground_summary(fixed, scale))
        self.place_cameras()
        return result

    def place_cameras(self):
        state = self.state
        if state.result is None:
            return None
        result, clip = state.result, session_clip(state)
        group = result.order.group
        # Every camera keeps the whole character of every frame of the window in
        # its picture: a distance too short for that is lengthened.
        placement = framed(pipeline.place_camera(result, clip, group, distance_m=state.camera_distance,
                                                 weighted=state.camera_weighted, side=state.camera_side),
                           result.positions, result.window, aspect=MAIN_SIZE[0] / MAIN_SIZE[1])
        state.camera = placement
        shown = placement.in_meters()
        self.view.stage.look(shown.position, shown.target, shown.up, shown.fov_deg)
        views = pipeline.comparison_views(result, clip, group, distance_m=state.camera_distance)
        self.classic_placements = {}
        for name, view in self.classic.items():
            p = framed(views[name], result.positions, result.window, aspect=VIEW_SIZE[0] / VIEW_SIZE[1]).in_meters()
            self.classic_placements[name] = p
            self.view.stage.look(p.position, p.target, p.up, p.fov_deg, view=view)
        self.camera_note.value = camera_summary(placement.how)
        return placement

    def export(self, kind: str, folder=None):
        """Write the final result as ``kind`` ("bvh", "glb", "html") in ``folder``."""
        state = self.state
        result = state.result
        if result is None:
            raise ValueError("nothing to export: exaggerate a clip first")
        folder = Path(folder or self.folder.value)
        folder.mkdir(parents=True, exist_ok=True)
        stem = f"{Path(str(state.clip.source)).stem or 'clip'}-{state.order_group}-{time.strftime('%H%M%S')}"
        path = folder / f"{stem}.{kind}"
        if kind == "bvh":
            path = pipeline.export_bvh(result, session_clip(state), path)
        elif kind == "glb":
            path = pipeline.export_glb(result, session_clip(state), path, expansion=state.expansion,
                                       camera=state.camera)
        elif kind == "html":
            from workbench.ui.export import standalone_html

            self.view.set_still_pose()
            for prepare in self.before_page:
                prepare()
            standalone_html(widgets.VBox(list(self.page_views)), path,
                            title=f"{stem} (cartoon-motion workbench)")
        else:
            raise ValueError(f"unknown export kind {kind!r}: expected 'bvh', 'glb' or 'html'")
        state.exports = [*state.exports, str(path)]
        self.export_list.value = "<br>".join(f"<code>{html.escape(p)}</code>" for p in state.exports)
        self.say(f"Wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
        return path
