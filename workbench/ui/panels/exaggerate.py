"""Exaggerate: a clip, an order (group, magnitude, start, duration), the paper's
velocity-curve exaggeration or the Cartoon Animation Filter, and a 3D view of the
result over the original (a ghost) with trails.

The step runs ``workbench.pipeline.core.run`` (exaggeration, then the ground
constraint when it is on) and puts the final result in ``state.result``: the
Mesh and Camera steps read that same result. Where the paper's F(t) falls below
0 the F(t) plot is marked and the status line offers the smoothed variant."""

from __future__ import annotations

import html
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.motion.bodymap import GROUP_NAMES
from workbench.ui import plots
from workbench.pipeline import core as pipeline
from workbench.ui.panels.base import Panel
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


def trail_points(body_map, group: str) -> list[int]:
    """The end point of each chain of a limb group (hands, feet, head)."""
    return sorted({int(chain[-1]) for chain in body_map.groups[group].chains if len(chain)})


def speeds(positions, frame_time: float) -> np.ndarray:
    """Speed of every point, (F, P), in the positions' units per second."""
    return np.linalg.norm(np.gradient(np.asarray(positions), frame_time, axis=0), axis=-1)


def session_clip(state) -> pipeline.Clip:
    """The session's clip as the pipeline's Clip."""
    return pipeline.Clip(state.clip, state.clip_positions, state.body_map)


def run_order(state) -> pipeline.Outcome:
    """Apply the session's order to its clip with its method, then the ground
    constraint when it is on -> the pipeline's Outcome (no camera: the Camera step
    places it with its own settings)."""
    order = pipeline.make_order(state.order_group, state.order_magnitude, state.order_start,
                                state.order_duration, state.method)
    return pipeline.run(session_clip(state), order, state.method, ground=state.ground, camera=False)


def negative_factor_note(negative) -> str:
    """The status line's warning where the paper's F(t) < 0 ('' when it is not)."""
    if not negative:
        return ""
    spans = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in negative.spans_seconds)
    return (f"F(t) falls below 0 over {spans} (lowest {negative.minimum:.2f}): the limb runs backwards "
            f"along its path there. The smoothed variant keeps F between 2 - B and B.")


class ExaggeratePanel(Panel):
    key = "exaggerate"
    title = "6. Exaggerate a motion"
    explanation = ("Inside the order's window the selected limbs move faster along their own path: "
                   "the velocity is multiplied by F(t), which rises from 1 to the magnitude B. The paper's "
                   "F keeps the distance travelled, so after its peak it falls below 1 (the limb slows "
                   "down) and, on long windows, below 0 (it runs backwards); the smoothed variant returns "
                   "to 1 at the end instead.<br>"
                   "Compare with the Cartoon Animation Filter, which adds an inverted, smoothed copy of "
                   "the acceleration (anticipation and follow-through).")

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
        self.negative_marks = plots.span_marks(self.factor_lines, "F < 0")
        self.factor_figure.marks = [*self.factor_figure.marks, self.negative_marks]
        self.smooth_button = widgets.Button(description="Use the smoothed variant", icon="magic",
                                            button_style="warning", layout={"display": "none"})
        self.smooth_button.on_click(lambda _: setattr(self.state, "method", "smooth"))
        self.speed_figure, self.speed_lines = plots.line_plot(
            SPEED_TITLE, "time (s)", "m/s", ["original", "exaggerated"],
            colors=["#868e96", "#d9480f"], width=PLOT_SIZE[0], height=PLOT_SIZE[1])
        self.plot_note = widgets.HTML("", layout={"width": f"{PLOT_SIZE[0]}px"})
        self.view = SkeletonView(*VIEW_SIZE, "Exaggerated (orange) over the original (grey)")
        # One playhead: Play, Pause and the slider move the view and a cursor on both plots.
        self.factor_cursor = self.view.playhead.add_cursor(self.factor_figure)
        self.speed_cursor = self.view.playhead.add_cursor(self.speed_figure)
        state.observe(lambda _: self.run(self.apply), ["order_group", "order_magnitude", "order_start",
                                                       "order_duration", "method", "clip", "ground"])
        return [widgets.HBox([self.clip_choice, self.path, self.load_button]),
                widgets.HBox([self.group, self.magnitude]), widgets.HBox([self.start, self.duration]),
                self.method, self.smooth_button, widgets.HBox([self.view.widget, widgets.VBox([self.factor_figure, self.speed_figure,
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
        clip = pipeline.load_clip(path)
        motion, positions, body_map = clip.motion, clip.positions, clip.body_map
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
        outcome = run_order(state)
        result = outcome.result
        with state.hold_trait_notifications():
            state.exaggerated = outcome.exaggerated
            state.ground_result = outcome.ground
            state.negative_factor = outcome.negative
            state.result = result
        self.when_shown(self.draw, result, outcome.negative)  # views and plots: once the step is on screen
        fallbacks = list(result.fallbacks)
        message = (f"{getattr(self, 'loaded', '')} Exaggerated {state.order_group} with B = "
                   f"{state.order_magnitude:.2f} from {state.order_start:.2f} s for "
                   f"{state.order_duration:.2f} s ({state.method})"
                   + (f"; {len(fallbacks)} coordinates kept as they were ("
                      + ", ".join(sorted({str(f["reason"]) for f in fallbacks})) + ")" if fallbacks else ""))
        warning = negative_factor_note(outcome.negative)
        if warning:
            self.say(f"{message}. Warning: {warning}", color="#c92a2a")
        else:
            self.say(message)
        self.smooth_button.layout.display = None if warning else "none"
        return result

    def draw(self, result, negative):
        state = self.state
        scale = float(state.clip.unit_scale)
        frame_time = float(result.frame_time)
        ends = trail_points(state.body_map, state.order_group)
        t = np.arange(result.positions.shape[0]) * frame_time
        end = ends[0] if ends else 0
        plots.set_lines(self.factor_lines, t, np.asarray(result.factor)[:, end].T)  # one curve per coordinate
        plots.set_spans(self.negative_marks, negative.spans_seconds)
        if result.velocities_exaggerated is not None:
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
            f"{relative}, original (gray) and exaggerated (orange)"
            + ("; the red bars on F = 0 mark where F(t) &lt; 0 for some joint of the group" if negative else "")
            + ".</span>")
        self.view.show(np.asarray(result.positions) * scale, frame_time, state.clip.skeleton.parents,
                       ghost=np.asarray(result.original) * scale, trail_points=ends)
