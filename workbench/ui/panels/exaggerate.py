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
from workbench.ui import palette, plots
from workbench.pipeline import core as pipeline
from workbench.ui.panels.base import Panel
from workbench.ui.view3d import SkeletonView

MAX_SECONDS = 30.0
# The 640 x 480 view sits beside the order's controls, so at 1280 x 800 it is
# on screen with the step's heading (the row wraps, controls under the view,
# in a narrower cell); the two plots follow, side by side, below.
VIEW_SIZE = (640, 480)
PLOT_SIZE = (460, 280)
CONTROLS_WIDTH = "380px"
FACTOR_TITLE = "Spacing curve F(t)"
SPEED_TITLE = "Speed of the limb's end"
METHOD_LABELS = (("Paper: velocity curve", "paper"), ("Paper, smoothed", "smooth"),
                 ("Cartoon Animation Filter", "caf"))


def peak_time(result) -> float:
    """Seconds at which the exaggeration is strongest (F's peak): the still picture to show."""
    fade = np.asarray(getattr(result, "fade", np.zeros(1)))
    return float(np.argmax(fade)) * float(result.frame_time) if fade.size and fade.max() > 0 else 0.0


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


def negative_factor_note(negative, method: str, magnitude: float) -> str:
    """The status line's warning where F(t) < 0 ('' when it is not)."""
    if not negative:
        return ""
    spans = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in negative.spans_seconds)
    remedy = pipeline.negative_factor_remedy(method, magnitude)
    return (f"F(t) falls below 0 over {spans} (lowest {negative.minimum:.2f}): the limb runs backwards "
            f"along its path there; {remedy}.")


class ExaggeratePanel(Panel):
    key = "exaggerate"
    title = "6. Exaggerate a motion"
    explanation = ("In the window the chosen limb keeps its path but covers it faster: its spacing "
                   "(how far it goes each frame) is multiplied by F(t), up to the magnitude B.<br>"
                   "<details><summary>More: easing, and the Cartoon Animation Filter</summary>F(t) eases "
                   "in from 1 to B. The paper's F keeps the distance travelled, so after its peak it slows "
                   "the limb (below 1) and, on long windows, runs it backwards (below 0); the smoothed "
                   "variant eases out to 1 instead. The Cartoon Animation Filter adds anticipation and "
                   "follow-through instead.</details>")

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
        self.method = widgets.ToggleButtons(options=METHOD_LABELS, style={"button_width": "250px"})
        for widget, name in ((self.group, "order_group"), (self.magnitude, "order_magnitude"),
                             (self.start, "order_start"), (self.duration, "order_duration"),
                             (self.method, "method")):
            self.bound(name, widget)
        self.factor_figure, self.factor_lines = plots.line_plot(
            FACTOR_TITLE, "time (s)", "F (times faster)", ["x", "y", "z"], width=PLOT_SIZE[0],
            height=PLOT_SIZE[1])
        self.negative_marks = plots.span_marks(self.factor_lines, "F < 0")
        self.factor_figure.marks = [*self.factor_figure.marks, self.negative_marks]
        self.smooth_button = widgets.Button(description="Use the smoothed variant", icon="magic",
                                            button_style="warning", layout={"display": "none", "width": "260px"})
        self.smooth_button.on_click(lambda _: setattr(self.state, "method", "smooth"))
        self.speed_figure, self.speed_lines = plots.line_plot(
            SPEED_TITLE, "time (s)", "m/s", ["original", "exaggerated"],
            colors=[palette.GHOST, palette.FIGURE], width=PLOT_SIZE[0], height=PLOT_SIZE[1])
        self.plot_note = widgets.HTML("", layout={"width": f"{PLOT_SIZE[0]}px"})
        self.view = SkeletonView(*VIEW_SIZE, "")
        self.view.stage.title.layout.display = "none"  # the caption is beside the view
        self.caption = widgets.HTML(
            f"<div style='font-size:16px;line-height:1.4'><b style='color:{palette.FIGURE}'>"
            f"{palette.FIGURE_NAME}</b>: exaggerated<br><b style='color:{palette.GHOST_TRAIL}'>"
            f"{palette.GHOST_NAME}</b>: the original motion<br>lines: the paths of the limb's ends</div>")
        # One playhead: Play, Pause and the slider move the view and a cursor on both plots.
        self.factor_cursor = self.view.playhead.add_cursor(self.factor_figure)
        self.speed_cursor = self.view.playhead.add_cursor(self.speed_figure)
        state.observe(lambda _: self.run(self.apply), ["order_group", "order_magnitude", "order_start",
                                                       "order_duration", "method", "clip", "ground"])
        for slider in (self.magnitude, self.start, self.duration):
            slider.layout.width = CONTROLS_WIDTH
        self.path.layout.width = CONTROLS_WIDTH
        controls = widgets.VBox([self.caption, self.clip_choice, self.group, self.magnitude, self.start,
                                 self.duration, self.method, self.smooth_button, self.path, self.load_button],
                                layout={"width": CONTROLS_WIDTH})
        return [widgets.HBox([self.view.widget, controls], layout={"flex_flow": "row wrap"}),
                widgets.HBox([plots.boxed(self.factor_figure), plots.boxed(self.speed_figure)],
                             layout={"flex_flow": "row wrap"}),
                self.plot_note]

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
        self.loaded = f"{Path(str(path)).stem} ({duration:.1f} s):"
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
        message = self.summary(result)
        warning = negative_factor_note(outcome.negative, state.method, float(state.order_magnitude))
        self.say(message, color="#b35900") if self.barely_moves(result) else self.say(message)
        if warning:  # the warning on its own line, in red
            self.status.value += (f"<br><span style='font-size:16px;color:#c92a2a'><b>Warning:</b> "
                                  f"{html.escape(warning)}</span>")
        self.smooth_button.layout.display = None if warning and state.method == "paper" else "none"
        return result

    @staticmethod
    def barely_moves(result) -> bool:
        """True when F stays at 1 for every coordinate of the limb: nothing to exaggerate."""
        factor = np.asarray(getattr(result, "factor", np.ones(1)))
        return bool(factor.size and np.allclose(factor, 1.0))

    def summary(self, result) -> str:
        """One plain sentence on what was done, or what to do instead."""
        state = self.state
        group = state.order_group.replace("_", " ")
        if self.barely_moves(result):
            return (f"The {group} barely moves from {state.order_start:.2f} s to "
                    f"{state.order_start + state.order_duration:.2f} s, so there is nothing to "
                    f"exaggerate: choose another window (start, duration) or another limb.")
        fallbacks = list(getattr(result, "fallbacks", []) or [])
        held = (f" ({len(fallbacks)} directions that hardly move keep their timing)" if fallbacks else "")
        return (f"{getattr(self, 'loaded', '')} The {group} moves up to {state.order_magnitude:.2f} times "
                f"faster from {state.order_start:.2f} s for {state.order_duration:.2f} s{held}.")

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
            f"<span style='font-size:16px;color:#444'>Left: the spacing curve F(t) of the limb's end "
            f"(<code>{html.escape(str(names[end]))}</code>), one line per direction: 1 is the original "
            f"timing, B at the peak. Right: how fast that end moves{relative}, original "
            f"({palette.GHOST_NAME}) and exaggerated ({palette.FIGURE_NAME}): ease in, a faster middle, "
            f"ease out"
            + ("; the red bars on F = 0 mark where F(t) &lt; 0 for some joint of the group" if negative else "")
            + ".</span>")
        self.view.show(np.asarray(result.positions) * scale, frame_time, state.clip.skeleton.parents,
                       ghost=np.asarray(result.original) * scale, trail_points=ends, window=result.window,
                       still_time=peak_time(result))
