"""Exaggerate: a clip, an order (group, magnitude, start, duration), the paper's
velocity-curve exaggeration or the Cartoon Animation Filter, and a 3D view of the
result over the original (a ghost) with trails."""

from __future__ import annotations

import html
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.motion.bodymap import GROUP_NAMES
from workbench.ui import plots
from workbench.ui.panels.base import Panel, stage
from workbench.ui.view3d import SkeletonView

MAX_SECONDS = 30.0
# The 3D view and the two plots beside it fit a ~850 px notebook cell (the row
# wraps, plots under the view, when it is narrower); the titles are short enough
# for their figures at the 20 px title font, the details are in the caption.
VIEW_SIZE = (440, 360)
PLOT_SIZE = (400, 240)
FACTOR_TITLE = "F(t) at the end point"
SPEED_TITLE = "End-point speed"
METHOD_LABELS = (("Paper: velocity curve", "paper"), ("Paper, smoothed", "smooth"),
                 ("Cartoon Animation Filter", "caf"))


def load_clip(path):
    """(Motion, positions (F, P, 3) in file units, BodyMap) of a BVH file."""
    from workbench.motion.bodymap import body_map
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics

    motion = load_bvh(path)
    positions = forward_kinematics(motion)
    return motion, positions, body_map(motion.skeleton, rest_positions=positions[0])


def trail_points(body_map, group: str) -> list[int]:
    """The end point of each chain of a limb group (hands, feet, head)."""
    return sorted({int(chain[-1]) for chain in body_map.groups[group].chains if len(chain)})


def speeds(positions, frame_time: float) -> np.ndarray:
    """Speed of every point, (F, P), in the positions' units per second."""
    return np.linalg.norm(np.gradient(np.asarray(positions), frame_time, axis=0), axis=-1)


def run_order(state):
    """Apply the session's order to its clip with its method -> ExaggerationResult."""
    velocity = stage("workbench.exaggeration.velocity")
    order = velocity.ExaggerationOrder(group=state.order_group, magnitude=float(state.order_magnitude),
                                       start=float(state.order_start), duration=float(state.order_duration),
                                       smooth=state.method == "smooth")
    frame_time = float(state.clip.frame_time)
    if state.method == "caf":
        caf = stage("workbench.exaggeration.caf")
        if caf is None:
            raise ValueError("the Cartoon Animation Filter (workbench.exaggeration.caf) is not available yet")
        # The filter has its own amplitude A (0: no change); B - 1 keeps "1 = unchanged".
        return caf.cartoon_filter(state.clip_positions, frame_time, state.body_map, order,
                                  amplitude=float(state.order_magnitude) - 1.0)
    return velocity.exaggerate(state.clip_positions, frame_time, state.body_map, order)


class ExaggeratePanel(Panel):
    key = "exaggerate"
    title = "6. Exaggerate a motion"
    explanation = ("Inside the order's window the selected limbs move faster along their own path: "
                   "the velocity is multiplied by F(t), which rises from 1 to the magnitude B and back.<br>"
                   "Compare with the Cartoon Animation Filter, which adds an inverted, smoothed copy of "
                   "the acceleration (anticipation and follow-through).")
    requires = ("workbench.exaggeration.velocity", "workbench.motion.bvh", "workbench.motion.kinematics")

    def build(self):
        state = self.state
        folder = self.options["sample_data"] / "clips"
        clips = sorted(folder.glob("*.bvh")) if folder.is_dir() else []
        # Nothing is selected until a clip is loaded; then the dropdown shows the
        # loaded clip, however it was loaded (a bundled one, a BVH path, the session).
        self.clip_choice = widgets.Dropdown(options=[(p.stem, str(p)) for p in clips], value=None,
                                            description="clip")
        self._showing_clip = False
        self.clip_choice.observe(self._on_clip_choice, "value")
        state.observe(lambda change: self._show_clip(change["new"]), "clip")
        self.path = widgets.Text(placeholder="or any BVH file: path/to/clip.bvh", description="BVH path",
                                 layout={"width": "420px"})
        self.load_button = widgets.Button(description="Load clip", icon="upload")
        self.load_button.on_click(lambda _: self.run(self.load))
        self.group = widgets.Dropdown(options=GROUP_NAMES, description="group")
        self.magnitude = widgets.FloatSlider(min=1.0, max=5.0, step=0.05, description="magnitude B",
                                             continuous_update=False)
        # Until a clip says how long it is, the sliders allow MAX_SECONDS (a slider
        # clamps its value, and the link would write the clamped value back).
        self.start = widgets.FloatSlider(min=0.0, max=MAX_SECONDS, step=0.01, description="start (s)",
                                         continuous_update=False)
        self.duration = widgets.FloatSlider(min=0.05, max=MAX_SECONDS, step=0.01, description="duration (s)",
                                            continuous_update=False)
        self.method = widgets.ToggleButtons(options=METHOD_LABELS, style={"button_width": "190px"})
        for widget, name in ((self.group, "order_group"), (self.magnitude, "order_magnitude"),
                             (self.start, "order_start"), (self.duration, "order_duration"),
                             (self.method, "method")):
            self.bound(name, widget)
        self.factor_figure, self.factor_lines = plots.line_plot(
            FACTOR_TITLE, "time (s)", "F", ["x", "y", "z"], width=PLOT_SIZE[0], height=PLOT_SIZE[1])
        self.speed_figure, self.speed_lines = plots.line_plot(
            SPEED_TITLE, "time (s)", "m/s", ["original", "exaggerated"],
            colors=["#868e96", "#d9480f"], width=PLOT_SIZE[0], height=PLOT_SIZE[1])
        self.plot_note = widgets.HTML("", layout={"width": f"{PLOT_SIZE[0]}px"})
        self.view = SkeletonView(*VIEW_SIZE, "Exaggerated (orange) over the original (grey)")
        # One playhead: Play, Pause and the slider move the view and a cursor on both plots.
        self.factor_cursor = self.view.playhead.add_cursor(self.factor_figure)
        self.speed_cursor = self.view.playhead.add_cursor(self.speed_figure)
        state.observe(lambda _: self.run(self.apply), ["order_group", "order_magnitude", "order_start",
                                                       "order_duration", "method", "clip"])
        return [widgets.HBox([self.clip_choice, self.path, self.load_button]),
                widgets.HBox([self.group, self.magnitude]), widgets.HBox([self.start, self.duration]),
                self.method, widgets.HBox([self.view.widget, widgets.VBox([self.factor_figure, self.speed_figure,
                                                                           self.plot_note])],
                                          layout={"flex_flow": "row wrap"})]

    def locked_reason(self):
        return None

    def _on_clip_choice(self, change):
        if change["new"] and not self._showing_clip:
            self.run(self.load, change["new"])

    def _show_clip(self, motion):
        """Select the loaded clip in the dropdown (a file outside the bundled
        clips joins the options under its name), without loading it again."""
        source = str(getattr(motion, "source", "") or "")
        self._showing_clip = True
        try:
            value = None
            if motion is not None and source:
                resolved = Path(source).resolve()
                value = next((v for _, v in self.clip_choice.options if Path(v).resolve() == resolved),
                             None)
                if value is None:  # (assigning options selects the first one: guarded too)
                    value = str(resolved)
                    self.clip_choice.options = [*self.clip_choice.options,
                                                (f"{resolved.stem} (file)", value)]
            self.clip_choice.value = value
        finally:
            self._showing_clip = False

    def load(self, path=None):
        path = path or self.path.value.strip() or self.clip_choice.value
        if not path:
            raise ValueError("choose a bundled clip or give the path of a BVH file")
        motion, positions, body_map = load_clip(path)
        state = self.state
        duration = motion.duration
        self.loaded = (f"Loaded {path}: {motion.n_frames} frames at {motion.fps:.0f} fps, "
                       f"{motion.skeleton.n_points} points, body map by {body_map.how}.")
        with state.hold_trait_notifications():
            state.body_map = body_map
            state.clip_positions = positions
            if state.order_start + state.order_duration > duration:
                state.order_start = 0.0
                state.order_duration = min(state.order_duration, duration)
            state.clip = motion
        for slider in (self.start, self.duration):
            slider.max = max(duration, 0.1)
        return motion

    def apply(self):
        state = self.state
        if state.clip is None or state.clip_positions is None:
            return None
        result = run_order(state)
        state.result = result
        self.when_shown(self.draw, result)  # the views and plots: once the step is on screen
        fallbacks = list(getattr(result, "fallbacks", []) or [])
        self.say(f"{getattr(self, 'loaded', '')} Exaggerated {state.order_group} with B = {state.order_magnitude:.2f} from "
                 f"{state.order_start:.2f} s for {state.order_duration:.2f} s ({state.method})"
                 + (f"; {len(fallbacks)} coordinates kept as they were ("
                    + ", ".join(sorted({str(f.get("reason", "?")) for f in fallbacks})) + ")"
                    if fallbacks else ""))
        return result

    def draw(self, result):
        state = self.state
        scale = float(state.clip.unit_scale)
        frame_time = float(result.frame_time)
        ends = trail_points(state.body_map, state.order_group)
        t = np.arange(result.positions.shape[0]) * frame_time
        end = ends[0] if ends else 0
        plots.set_lines(self.factor_lines, t, np.asarray(result.factor)[:, end].T)  # one curve per coordinate
        if result.velocities_original is not None and result.velocities_exaggerated is not None:
            pair = [np.linalg.norm(np.asarray(v)[:, end], axis=-1)
                    for v in (result.velocities_original, result.velocities_exaggerated)]
            relative = ", relative to the group's root"
        else:
            pair = [speeds(p, frame_time)[:, end] for p in (result.original, result.positions)]
            relative = ""
        plots.set_lines(self.speed_lines, t, np.stack(pair) * scale)
        names = state.clip.skeleton.names
        self.plot_note.value = (
            f"<span style='font-size:14px;color:#444'>End point of {html.escape(state.order_group)}: "
            f"<code>{html.escape(str(names[end]))}</code>; F(t) per coordinate and its speed"
            f"{relative}, original (grey) and exaggerated (orange).</span>")
        self.view.show(np.asarray(result.positions) * scale, frame_time, state.clip.skeleton.parents,
                       ghost=np.asarray(result.original) * scale, trail_points=ends)
