"""Live performance: the clip loops in the 3D view, and a gesture performed at
any moment exaggerates it from the clip time at which the press began.

The paper's loop (section 3): the user watches the character move and, when
they like, orders an exaggeration with the remote. Here:

1. the clip loops in a ``SkeletonView`` (grey ghost: the clip as it was);
2. a gesture comes from any capture source (the simulated remote's button, a
   Wii Remote or Joy-Con held on B, a replayed recording, a stroke on the
   drawing pad of ``workbench.ui.drawingpad``, pen down standing for the
   press); the moment B is pressed, the playhead's clip time is noted
   (``press``; see ``workbench.ui.playhead`` for how the kernel knows it);
3. on release the recording is recognised (``GestureRecognizer.predict``) and
   measured (``workbench.capture.measure``): the order is the recognised
   gesture's limb group, magnitude B and duration, starting at the press time;
4. ``workbench.pipeline.orders.Performance`` applies it on top of the
   earlier orders (the rule for overlaps is in its docstring), the pipeline's
   ground constraint corrects the whole performance (the view, the timeline
   and every export show that one, final result), and the view is sent the
   tracks that changed, in a new action started at the playhead's time: the
   loop goes on where it was, now exaggerated.

The orders sit on a timeline under the view (gesture, time, group, B), each
with a Remove button; ``export`` writes the whole performance as BVH, glTF or
a standalone HTML page. ``LivePerformance`` works on its own in a notebook::

    live = LivePerformance.from_bvh("sample_data/clips/wave.bvh", recognizer)
    live                     # shows the view, the controls and the timeline
    live.perform_simulated("circle")    # or press the button under the view
"""

from __future__ import annotations

import html
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.motion.bodymap import GROUP_NAMES
from workbench.pipeline import core as pipeline
from workbench.pipeline.orders import Performance, TimedOrder
from workbench.ui import palette
from workbench.ui.panels.base import widen_descriptions
from workbench.ui.view3d import SkeletonView

__all__ = ["LivePerformance", "Release", "SOURCES"]

SOURCES = (("Simulated remote (its B button)", "simulated"), ("Drawing pad (draw the gesture)", "drawing"),
           ("Replay the last recording", "replay"), ("Wii Remote (hold B)", "wiimote"),
           ("Joy-Con (hold B)", "joycon"))
PAD_SIZE = (320, 200)
SIDE_WIDTH = 340
MIN_LANES = 3  # the timeline's height holds this many orders before its lanes get thinner
VIEW_SIZE = (640, 480)  # on screen at 1280 x 800 with the side column beside it


#: an order that moves no joint by more than this share of the figure's height changes nothing visible
STILL_FRACTION = 0.005


def largest_change(before, after) -> float:
    """The largest distance a joint moved from ``before`` to ``after`` (F, P, 3), file units."""
    before, after = np.asarray(before, dtype=np.float64), np.asarray(after, dtype=np.float64)
    if before.shape != after.shape or before.size == 0:
        return float("inf")
    return float(np.sqrt(((after - before) ** 2).sum(axis=-1)).max())


def figure_height(positions) -> float:
    """The figure's height (file units): the largest vertical spread of its joints in one frame."""
    positions = np.asarray(positions, dtype=np.float64)
    return float(np.ptp(positions[..., 1], axis=1).max()) if positions.size else 0.0


@dataclass
class Release:
    """What one gesture's release did: ``order`` (None when it was not
    recognised), ``label``, and timings: ``wall`` (time.time() at release),
    ``kernel_s`` (recognise, measure, exaggerate and send)."""

    label: str
    order: TimedOrder | None
    wall: float
    kernel_s: float
    message: str
    #: the largest move of a joint the order made (file units; 0 when none or not applied)
    change: float = 0.0


class LivePerformance:
    """A clip looping in the 3D view, exaggerated by gestures performed while it plays.

    Parameters
    ----------
    clip : a ``workbench.pipeline.core.Clip`` (motion, positions, body map)
    recognizer : a fitted GestureRecognizer (``predict``), or None until one exists
    limb_groups : gesture label -> limb group (default: the recogniser's own
        groups, else ``right_arm``)
    method : "paper", "smooth" or "caf"
    ground : apply the ground constraint to the whole performance (default True)
    realtime : sources stream at their own pace (False: as fast as possible, tests)
    """

    def __init__(self, clip, recognizer=None, *, limb_groups=None, method: str = "paper",
                 ground: bool = True, realtime: bool = True, view: SkeletonView | None = None):
        self.clip = clip
        self.motion = clip.motion
        self.body_map = clip.body_map
        self.ground = bool(ground)
        self.final = None  # the performance after the ground constraint (an ExaggerationResult), or None
        self.ground_fix = None
        self.recognizer = recognizer
        self.limb_groups = dict(limb_groups or {})
        self.realtime = realtime
        self.scale = float(clip.unit_scale)
        self.performance = Performance(clip.positions, clip.frame_time, clip.body_map, method)
        self.view = view or SkeletonView(*VIEW_SIZE, "Live: the clip loops; perform a gesture at any moment")
        self.playhead = self.view.playhead
        self.releases: list[Release] = []
        self.pressed_at: float | None = None
        self.press_wall: float | None = None
        self.last_recording = None
        self._busy = threading.Lock()
        self._thread = None
        self.status = widgets.HTML("")
        self.source = widgets.Dropdown(options=SOURCES, description="perform with",
                                       style={"description_width": "initial"}, layout={"width": "320px"})
        self.gesture = widgets.Dropdown(options=self._gestures(), description="gesture")
        self.perform_button = widgets.Button(description="Perform (press B)", button_style="primary",
                                             layout={"width": "200px", "margin": "4px 0 4px 0"})
        self.perform_button.on_click(lambda _: self._guarded(self.perform))
        # The drawing pad: pen down is the press (the clip time is noted), pen up the release.
        from workbench.ui.drawingpad import DrawingPad

        self.pad = DrawingPad(lambda xy, t: self._guarded(self.perform_stroke, xy, t),
                              on_down=lambda: self._guarded(self.press), size=PAD_SIZE)
        self.pad_box = widgets.VBox([
            widgets.HTML("<span style='font-size:15px'>Draw the gesture here while the clip plays; the "
                         "order starts where the clip was when the pen went down.</span>",
                         layout={"width": f"{PAD_SIZE[0]}px"}),
            self.pad.canvas], layout={"display": "none"})
        self.source.observe(lambda _: self._show_source(), "value")
        self.method = widgets.ToggleButtons(options=[("Paper", "paper"), ("Smoothed", "smooth"),
                                                     ("Cartoon Animation Filter", "caf")], value=method,
                                            style={"button_width": "300px"})
        self.method.observe(lambda change: self._guarded(self.set_method, change["new"]), "value")
        self.timeline_figure, self.timeline_lines = self._timeline_figure()
        self.playhead.add_cursor(self.timeline_figure)
        self.order_rows = widgets.VBox([])
        self._rows: list = []  # (order, row widget) shown on the timeline
        self._empty_row = widgets.HTML("<span style='font-size:16px;color:#555'>No orders yet: perform a "
                                       "gesture while the clip plays.</span>")
        # The view and its timeline on the left; how to perform, and what happened, on the right,
        # beside the view (on a 1280 x 800 screen both are seen without scrolling).
        side = widgets.VBox([
            widgets.HTML("<b style='font-size:16px'>Perform</b>"), self.source, self.gesture,
            self.perform_button, self.pad_box, self.status,
            widgets.HTML("<b style='font-size:16px'>Method</b>"), self.method],
            layout={"width": f"{SIDE_WIDTH}px", "margin": "0 0 0 12px"})
        self.widget = widgets.HBox([widgets.VBox([self.view.widget, self.timeline_figure, self.order_rows]),
                                    side])
        widen_descriptions(self.widget)
        self.show()

    @classmethod
    def from_bvh(cls, path, recognizer=None, **options):
        """A live performance of the BVH clip at ``path``."""
        return cls(pipeline.load_clip(path), recognizer, **options)

    def _ipython_display_(self):
        from IPython.display import display

        display(self.widget)

    # -- the loop ----------------------------------------------------------------
    @property
    def orders(self) -> list[TimedOrder]:
        return list(self.performance.orders)

    @property
    def positions(self) -> np.ndarray:
        """(F, P, 3) file units: the final performance (every order, then the ground constraint)."""
        return self.performance.original if self.final is None else self.final.positions

    def _finish(self):
        """Every order's result combined, then the ground constraint: the one result
        the view shows and the exports write."""
        combined = self.performance.result()
        self.final, self.ground_fix = combined, None
        if combined is not None and self.ground:
            self.final, self.ground_fix = pipeline.ground_result(combined, self.clip)

    def show(self):
        """Send the performance as it is now (only the tracks that changed go)."""
        self._finish()
        groups = {order.group for order in self.performance.orders}
        ends = sorted({int(chain[-1]) for g in groups for chain in self.body_map.groups[g].chains if len(chain)})
        self.view.show(self.positions * self.scale, self.performance.frame_time,
                       self.motion.skeleton.parents, ghost=self.performance.original * self.scale,
                       trail_points=ends)
        self._draw_timeline()

    def play(self):
        self.playhead.play()

    def press(self) -> float:
        """B went down: note the clip time the browser shows now (from the page's
        own report when there is one, see ``workbench.ui.playhead``)."""
        self.press_wall, self.pressed_at = self.playhead.shown_now()
        self.say(f"B pressed at {self.pressed_at:.2f} s of the clip: perform the gesture, then release")
        return self.pressed_at

    def release(self, recording, pressed_at: float | None = None) -> Release:
        """B came up: recognise and measure ``recording``; the order starts at
        ``pressed_at`` (default: the time noted by ``press``; without one, the
        playhead's time minus the time B was held, on the loop)."""
        wall, started = time.time(), time.perf_counter()
        if self.recognizer is None:
            raise ValueError("no recogniser yet: train one (step 4) before performing live")
        from workbench.capture.measure import measure

        self.last_recording = recording
        prediction = self.recognizer.predict(recording)
        measurement = measure(recording)
        if pressed_at is None:
            pressed_at = self.pressed_at
        if pressed_at is None:
            duration = self.performance.duration
            pressed_at = (self.playhead.time() - measurement.duration_s) % duration if duration > 0 else 0.0
        self.pressed_at = None
        if not prediction.accepted:
            message = (f"Not recognised (closest: {prediction.best_label}): no order. Perform it again, "
                       "more like its recordings.")
            release = Release(prediction.label, None, wall, time.perf_counter() - started, message)
            self.releases.append(release)
            self.say(message, "#c92a2a")
            return release
        label = prediction.label
        group = self.limb_groups.get(label) or getattr(self.recognizer, "groups", {}).get(label) or "right_arm"
        if group not in GROUP_NAMES:
            group = "right_arm"
        order = TimedOrder(label, group, float(measurement.magnitude), float(pressed_at),
                           float(max(measurement.duration_s, 0.05)))
        before = self.positions
        try:
            order = self.add_order(order)
        except ValueError as error:
            release = Release(label, None, wall, time.perf_counter() - started, str(error))
            self.releases.append(release)
            self.say(str(error), "#c92a2a")
            return release
        change = largest_change(before, self.positions)
        message = (f"{label}: {group} x{order.magnitude:.2f} from {order.start:.2f} s for "
                   f"{order.duration:.2f} s")
        release = Release(label, order, wall, time.perf_counter() - started, message, change)
        self.releases.append(release)
        if change < STILL_FRACTION * figure_height(before):
            # A limb that does not move in the window has no speed to exaggerate.
            self.say(f"Order {len(self.performance.orders)}: {message}: the {group.replace('_', ' ')} "
                     "hardly moves then, so nothing changes. Try it where that limb moves, or "
                     "give the gesture another limb group.", "#e67700")
        else:
            self.say(f"Order {len(self.performance.orders)}: {message} (ready in "
                     f"{release.kernel_s * 1000:.0f} ms)")
        return release

    def add_order(self, order: TimedOrder) -> TimedOrder:
        """Apply ``order`` on top of the others and show the result, as a
        recognised gesture's release does (an order typed in a notebook, or
        one kept from an earlier performance); returns it as applied (fitted
        to the clip). A ValueError says why an order cannot be applied."""
        order = self.performance.add(order)
        self.show()
        return order

    def remove(self, index: int) -> TimedOrder:
        removed = self.performance.remove(index)
        self.show()
        self.say(f"Removed order {index + 1} ({removed.gesture} at {removed.start:.2f} s)")
        return removed

    def _remove_order(self, order):
        index = next(i for i, o in enumerate(self.performance.orders) if o is order)
        return self.remove(index)

    def clear(self):
        self.performance.clear()
        self.show()

    def set_method(self, method: str):
        pipeline.check_method(method)
        if self.method.value != method:
            self.method.value = method  # comes back here through the observer
            return
        self.performance.set_method(method)
        self.show()

    # -- gestures from the capture sources ----------------------------------------
    def perform_source(self, source, wait: bool = False, timeout: float | None = 60.0):
        """Run a capture source (``workbench.capture.sources``) in the background:
        its first sample with B held calls ``press``, its end ``release``.
        ``wait`` blocks until the order is applied and returns the Release."""
        from workbench.capture.recording import BUTTON_B

        if not self._busy.acquire(blocking=False):
            raise RuntimeError("a gesture is still being performed: wait for its release")
        self.pressed_at = None

        def on_sample(sample):
            if self.pressed_at is None and sample.buttons & BUTTON_B:
                self.press()

        outcome = {}

        def run():
            try:
                recording = source.wait(timeout)
                outcome["release"] = self.release(recording)
            except BaseException as error:  # shown, kept for the caller
                outcome["error"] = error
                self.say(f"{type(error).__name__}: {error}", "#c92a2a")
            finally:
                self._busy.release()

        try:
            source.start(on_sample)
        except BaseException:
            self._busy.release()
            raise
        self._thread = threading.Thread(target=run, name="live-gesture", daemon=True)
        self._thread.start()
        if not wait:
            return self._thread
        self._thread.join()
        if "error" in outcome:
            raise outcome["error"]
        return outcome["release"]

    def perform_simulated(self, gesture: str, *, seed: int | None = None, size: float = 1.0, wait: bool = False):
        """The simulated remote performs ``gesture`` now (B is pressed after its rest)."""
        from workbench.capture.sources import SimulatedSource

        seed = len(self.releases) + 1000 if seed is None else seed
        return self.perform_source(SimulatedSource(gesture, seed=seed, size=size, realtime=self.realtime),
                                   wait=wait)

    def perform_recording(self, recording, wait: bool = False):
        """Replay a Recording (or a recording file) as if performed now."""
        from workbench.capture.sources import ReplaySource

        return self.perform_source(ReplaySource(recording, realtime=self.realtime), wait=wait)

    def perform_stroke(self, xy, t, pressed_at: float | None = None) -> Release:
        """A drawing-pad stroke: pixels (n, 2) at times (n,) seconds; the order
        starts at ``pressed_at`` (the clip time when the pen went down; default
        the time ``press`` noted at pen down)."""
        from workbench.capture.sources import drawing_to_recording

        return self.release(drawing_to_recording(xy, t, label="drawing"), pressed_at)

    def _show_source(self):
        """The controls of the chosen source: the pad for drawing, the gesture for the simulated remote."""
        kind = self.source.value
        self.pad_box.layout.display = None if kind == "drawing" else "none"
        self.gesture.layout.display = None if kind == "simulated" else "none"
        self.perform_button.layout.display = "none" if kind == "drawing" else None
        if kind == "drawing":
            self.say("Draw the gesture on the pad: pen down is the press, pen up the release.", "#1864ab")

    def perform(self):
        """What the Perform button does, with the chosen source."""
        kind = self.source.value
        if kind == "drawing":
            raise ValueError("the drawing pad performs by itself: draw the gesture on it")
        if kind == "simulated":
            return self.perform_simulated(self.gesture.value)
        if kind == "replay":
            if self.last_recording is None:
                raise ValueError("nothing to replay yet: record a gesture, or perform one first")
            return self.perform_recording(self.last_recording)
        from workbench.capture.sources import JoyConSource, WiimoteSource

        return self.perform_source((WiimoteSource if kind == "wiimote" else JoyConSource)(max_wait_s=30.0))

    # -- export ------------------------------------------------------------------
    def export(self, kind: str, folder, *, expansion: float = 2.0, camera=None) -> Path:
        """The whole performance (the clip with every order) as ``kind``: "bvh",
        "glb" (with the deformed mesh, each order swelling its own group while
        it is on, and the orders listed in the file's ``extras``) or "html" (the
        view's page, playing without a kernel, with the list of orders)."""
        result = self.final
        if result is None:
            raise ValueError("nothing to export yet: perform at least one gesture")
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        stem = f"{Path(str(getattr(self.motion, 'source', '') or 'clip')).stem or 'clip'}-live-" \
               f"{len(self.performance.orders)}orders-{time.strftime('%H%M%S')}"
        path = folder / f"{stem}.{kind}"
        if kind == "bvh":
            return Path(pipeline.export_bvh(result, self.clip, path))
        if kind == "glb":
            return Path(pipeline.export_glb(result, self.clip, path, expansion=expansion, camera=camera,
                                            swellings=self.performance.swellings(),
                                            extras={"orders": self.performance.describe()}))
        if kind == "html":
            from workbench.ui.export import standalone_html

            self.view.set_still_pose(self.playhead.time())
            listing = widgets.HTML(self._orders_html(), layout={"width": f"{VIEW_SIZE[0]}px"})
            return standalone_html(widgets.VBox([self.view.page_widget, listing]), path,
                                   title=f"{stem} (cartoon-motion workbench)")
        raise ValueError(f"unknown export kind {kind!r}: expected 'bvh', 'glb' or 'html'")

    # -- widgets -----------------------------------------------------------------
    def _gestures(self):
        labels = list(getattr(self.recognizer, "labels_", None) or [])
        from workbench.capture.simulated import GESTURES

        return [g for g in GESTURES if not labels or g in labels] or list(GESTURES)

    def set_recognizer(self, recognizer, limb_groups=None):
        self.recognizer = recognizer
        if limb_groups is not None:
            self.limb_groups = dict(limb_groups)
        self.gesture.options = self._gestures()

    def _timeline_figure(self):
        """The orders as bars on the clip's time axis, one lane each (the first on
        top), each labelled with its number, gesture, group and B."""
        import bqplot as bq

        x_scale = bq.LinearScale(min=0.0, max=max(self.performance.duration, 0.01))
        y_scale = bq.LinearScale(min=-0.6, max=MIN_LANES - 0.4, reverse=True)
        scales = {"x": x_scale, "y": y_scale}
        lines = bq.Lines(x=np.zeros((1, 2)), y=np.full((1, 2), -10.0), scales=scales,
                         colors=[palette.NEUTRAL], stroke_width=10, visible=False)
        self.timeline_labels = bq.Label(x=[0.0], y=[0.0], text=[""], scales=scales, colors=["#212529"],
                                        default_size=14, align="start", y_offset=-13, visible=False)
        axes = [bq.Axis(scale=x_scale, label="clip time (s)", tick_style={"font-size": "14px"},
                        label_offset="34px", tick_format=".3~g")]
        figure = bq.Figure(marks=[lines, self.timeline_labels], axes=axes, display_toolbar=False,
                           title="Orders on the clip's timeline", title_style={"font-size": "16px"},
                           fig_margin={"top": 36, "bottom": 44, "left": 24, "right": 24},
                           layout={"width": f"{VIEW_SIZE[0]}px", "height": "170px"})
        return figure, lines

    def _draw_timeline(self):
        orders = self.performance.orders
        colors = palette.gesture_colors([*self._gestures(), *(o.gesture for o in orders)])
        lanes = np.arange(len(orders), dtype=np.float64)
        with self.timeline_lines.hold_sync(), self.timeline_labels.hold_sync():
            if orders:
                self.timeline_lines.x = np.array([[o.start, o.start + o.duration] for o in orders])
                self.timeline_lines.y = np.stack([lanes, lanes], axis=1)
                self.timeline_lines.colors = [colors[o.gesture] for o in orders]
                self.timeline_labels.x = np.array([o.start for o in orders])
                self.timeline_labels.y = lanes
                self.timeline_labels.text = [f"{k + 1}. {o.gesture} \u2192 {o.group}, B {o.magnitude:.2f}"
                                             for k, o in enumerate(orders)]
            self.timeline_lines.visible = self.timeline_labels.visible = bool(orders)
        self.timeline_lines.scales["y"].max = max(len(orders), MIN_LANES) - 0.4
        rows = []
        kept = {id(order): row for order, row in self._rows}  # a row is made once per order
        self._rows = []
        for index, order in enumerate(orders):
            row = kept.get(id(order))
            if row is None:
                button = widgets.Button(description="Remove", layout={"width": "90px"})
                button.on_click(lambda _, order=order: self._guarded(self._remove_order, order))
                row = widgets.HBox([widgets.HTML(layout={"width": f"{VIEW_SIZE[0] - 100}px"}), button])
            row.children[0].value = (
                f"<span style='font-size:16px'><b style='color:{colors[order.gesture]}'>&#9632;</b> "
                f"{index + 1}. <code>{html.escape(order.gesture)}</code> at {order.start:.2f} s &rarr; "
                f"<code>{html.escape(order.group)}</code>, B = {order.magnitude:.2f}, "
                f"{order.duration:.2f} s</span>")
            self._rows.append((order, row))
            rows.append(row)
        if not rows:
            rows = [self._empty_row]
        self.order_rows.children = rows

    def _orders_html(self) -> str:
        """The orders as an HTML list (for the exported page)."""
        items = "".join(
            f"<li><code>{html.escape(o.gesture)}</code> at {o.start:.2f} s &rarr; "
            f"<code>{html.escape(o.group)}</code>, B = {o.magnitude:.2f}, {o.duration:.2f} s</li>"
            for o in self.performance.orders)
        return (f"<div style='font-size:16px'><b>{len(self.performance.orders)} orders</b>, applied in "
                f"this order:<ol>{items}</ol></div>")

    def say(self, message: str, color: str = "#2b8a3e"):
        self.status.value = f"<span style='font-size:16px;color:{color}'>{html.escape(message)}</span>"

    def _guarded(self, action, *args):
        try:
            return action(*args)
        except Exception as error:  # shown in the status line, then raised
            self.say(f"{type(error).__name__}: {error}", "#c92a2a")
            raise
