"""Exaggerate: a clip, an order (group, magnitude, start, duration), the paper's
velocity-curve exaggeration or the Cartoon Animation Filter, and a 3D view of the
result over the original (a ghost) with trails."""

from __future__ import annotations

import html
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.motion.bodymap import GROUP_NAMES
from workbench.ui import palette, plots
from workbench.ui.panels.base import Panel, stage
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
    explanation = ("In the window the chosen limb keeps its path but covers it faster: its spacing "
                   "(how far it goes each frame) is multiplied by F(t), which eases in from 1 to the "
                   "magnitude B and out again.<br>The Cartoon Animation Filter instead adds anticipation "
                   "and follow-through.")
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
        self.method = widgets.ToggleButtons(options=METHOD_LABELS, style={"button_width": "250px"})
        for widget, name in ((self.group, "order_group"), (self.magnitude, "order_magnitude"),
                             (self.start, "order_start"), (self.duration, "order_duration"),
                             (self.method, "method")):
            self.bound(name, widget)
        self.factor_figure, self.factor_lines = plots.line_plot(
            FACTOR_TITLE, "time (s)", "F (times faster)", ["x", "y", "z"], width=PLOT_SIZE[0],
            height=PLOT_SIZE[1])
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
        state.observe(lambda _: self.run(self.apply), ["order_group", "order_magnitude", "order_start",
                                                       "order_duration", "method", "clip"])
        for slider in (self.magnitude, self.start, self.duration):
            slider.layout.width = CONTROLS_WIDTH
        controls = widgets.VBox([self.caption, self.clip_choice, self.group, self.magnitude, self.start, self.duration,
                                 self.method, widgets.HBox([self.path], layout={"width": CONTROLS_WIDTH}),
                                 self.load_button], layout={"width": CONTROLS_WIDTH})
        self.path.layout.width = CONTROLS_WIDTH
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
        motion, positions, body_map = load_clip(path)
        state = self.state
        duration = motion.duration
        self.loaded = f"{Path(str(path)).stem}: {duration:.1f} s at {motion.fps:.0f} frames per second."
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
        self.draw(result)
        self.say(self.summary(result), *self._message_color(result))
        return result

    def _message_color(self, result):
        return () if not self.barely_moves(result) else ("#b35900",)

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
        held = (f" Parts of the limb that hardly move in the window ({len(fallbacks)} of its coordinates) "
                "keep their own timing." if fallbacks else "")
        return (f"{getattr(self, 'loaded', '')} The {group} goes up to {state.order_magnitude:.2f} times "
                f"faster from {state.order_start:.2f} s for {state.order_duration:.2f} s.{held}")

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
            f"<span style='font-size:16px;color:#444'>Left: the spacing curve F(t) of the limb's end "
            f"(<code>{html.escape(str(names[end]))}</code>), one line per direction: 1 is the original "
            f"timing, B at the peak. Right: how fast that end moves{relative}, original "
            f"({palette.GHOST_NAME}) and exaggerated ({palette.FIGURE_NAME}): ease in, a faster middle, "
            f"ease out.</span>")
        self.view.show(np.asarray(result.positions) * scale, frame_time, state.clip.skeleton.parents,
                       ghost=np.asarray(result.original) * scale, trail_points=ends)
