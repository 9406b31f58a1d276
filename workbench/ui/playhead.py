"""One playhead per step: Play, Pause and a time slider that drive every 3D view
of the step and a cursor on every time plot.

How the kernel knows the browser's playback time
------------------------------------------------
The browser plays each view's AnimationAction on its own (three.js advances it
by the wall-clock time between the frames it draws), so nothing is sent per
frame. The kernel cannot compute what the page shows from its own clock: a time
it sends is applied a message latency later, and three.js then adds the whole
time since the last frame drawn (up to a second with software WebGL on a
loaded machine). So the page reports it: ``workbench.ui.browserclock`` follows
the action of the step's first view and sends (action time, frame wall clock)
whenever the picture stops following its last report. The playhead's time is

    t(w) = (time + (w - wall) * scale) mod duration

from the page's latest report once that report shows the kernel's latest move;
until then (and without a browser, as in the tests) the kernel's own
clip-time arithmetic: it noted the clip time ``t0`` and its clock ``c0`` when
it last (re)started or moved the action, and assumes

    t(c) = (t0 + (c - c0)) mod duration         (paused: t0)

``shown(wall)`` is what the page showed at a past instant (the report in force
then): a live order's press is timed with it. A new action (a parameter
change, a live order) is started at the current time, so the picture continues
where it was instead of jumping to 0. tests/browser/test_live.py reads the
action's time in the page and compares with the kernel's.

While playing, a ticker thread moves the slider and the plot cursors about ten
times a second (the slider follows Play); a value the user drags in moves every
view there (``seek``). The ticker's own writes are told apart (a flag while
writing, and the values written lately when the page sends them back), so they
do not seek.
"""

from __future__ import annotations

import threading
import time as _time
from collections import deque

import ipywidgets as widgets
import numpy as np

__all__ = ["Playhead", "sync_action", "add_cursor", "CURSOR_COLOR"]

CURSOR_COLOR = "#212529"
# A slider value from the page within ECHO_TOLERANCE of one the kernel wrote in
# the last ECHO_WINDOW_S seconds is that write coming back, not the user's.
ECHO_WINDOW_S = 5.0
ECHO_TOLERANCE = 0.004  # under the slider's step (0.01), over float rounding


def sync_action(action, playing: bool, seconds: float) -> None:
    """Put a pythreejs AnimationAction at ``seconds``, running or held.

    Held is a time scale of 0 on a running action: pythreejs's play() always
    unpauses in the browser, and a paused three.js action does not apply a new
    time to the pose. One state message (time scale, time); ``play`` only the
    first time: in the page every play (and pause, stop) sends the state of
    every node under the action's root back to the kernel, about a hundred
    messages for a skeleton, each echoed back to the page. The time is sent
    even when the kernel's value did not change, since the page's action has
    moved on from the value last sent.
    """
    seconds = float(seconds)
    unchanged = action.time == seconds
    with action.hold_sync():
        action.paused = False
        action.timeScale = 1.0 if playing else 0.0
        action.time = seconds
    if unchanged:
        action.send_state("time")
    if not getattr(action, "_started", False):
        action._started = True
        action.play()


def add_cursor(figure, color: str = CURSOR_COLOR):
    """A vertical line across ``figure`` (a bqplot Figure whose first mark has an
    ``x`` scale) at x = 0; returns the Lines mark (move it with ``x = [t, t]``).
    Its own y scale runs 0..1, so it spans the plot whatever the data's range."""
    import bqplot as bq

    x_scale = figure.marks[0].scales["x"]
    cursor = bq.Lines(x=np.zeros(2), y=np.array([0.0, 1.0]),
                      scales={"x": x_scale, "y": bq.LinearScale(min=0.0, max=1.0)},
                      colors=[color], stroke_width=2, line_style="dashed", display_legend=False)
    figure.marks = [*figure.marks, cursor]
    return cursor


class Playhead:
    """The clock of one step, its controls and everything that follows it.

    ``views`` have ``sync_to(playing, seconds)`` (SkeletonView, MeshView);
    ``cursors`` are bqplot Lines made by ``add_cursor``. ``widget`` holds
    Play, Pause, the time slider and ``extra`` buttons.

    clock : a monotonic clock in seconds (replaceable in tests)
    tick_s : how often the slider and cursors follow a playing clip (None: never,
        for tests that call ``tick()`` themselves)
    """

    def __init__(self, duration: float = 0.0, *, clock=_time.monotonic, tick_s: float | None = 0.1):
        self.clock = clock
        self.duration = max(float(duration), 0.0)
        self.playing = False
        self._t0, self._c0 = 0.0, clock()
        self.views: list = []
        self.cursors: list = []
        self.listeners: list = []  # called with the time after every play / pause / seek / tick
        self.tick_s = tick_s
        self._ticker = None
        self._stop = threading.Event()
        self._lock = threading.RLock()
        self._writing = False
        self._written = deque(maxlen=64)  # (clock, value) of the kernel's latest slider writes
        self.browser = None  # the page's reports (a BrowserClock), made with the first action
        self.play_button = widgets.Button(description="\u25b6 Play", layout={"width": "90px"})
        self.pause_button = widgets.Button(description="\u275a\u275a Pause", layout={"width": "105px"})
        self.scrub = widgets.FloatSlider(value=0.0, min=0.0, max=max(self.duration, 0.01), step=0.01,
                                         description="time (s)", continuous_update=True,
                                         readout_format=".2f", layout={"width": "340px"},
                                         style={"description_width": "initial"})
        self.play_button.on_click(lambda _: self.play())
        self.pause_button.on_click(lambda _: self.pause())
        self.scrub.observe(self._on_scrub, "value")
        self.widget = widgets.HBox([self.play_button, self.pause_button, self.scrub])

    # -- the clock ---------------------------------------------------------------
    def time(self, at: float | None = None) -> float:
        """Clip time in seconds the browser shows at clock time ``at`` (default
        now): from the page's report when it shows the kernel's latest move,
        else the kernel's arithmetic."""
        report = self.browser.current() if self.browser is not None else None
        with self._lock:
            if self.duration <= 0:
                return 0.0
            if report is not None and self.clock is _time.monotonic:
                wall = _time.time() if at is None else _time.time() - (self.clock() - float(at))
                return min(report.at(wall), self.duration)
            if not self.playing:
                return min(self._t0, self.duration)
            now = self.clock() if at is None else float(at)
            return float((self._t0 + (now - self._c0)) % self.duration)

    def time_at_wall(self, wall_seconds: float) -> float:
        """Clip time the page showed at a wall-clock instant (``time.time()``
        seconds, comparable with the page's ``performance.timeOrigin +
        performance.now()``): from the page's report in force then; without
        reports the kernel's arithmetic (which assumes ``clock`` is
        ``time.monotonic``)."""
        shown = self.browser.shown(wall_seconds) if self.browser is not None else None
        if shown is not None:
            return min(shown, self.duration)
        return self.time(self.clock() - (_time.time() - float(wall_seconds)))

    def shown_now(self) -> tuple[float, float]:
        """(wall, clip time): what the page shows at this wall-clock instant
        (``time.time()``), from its report in force now, else ``time()``."""
        wall = _time.time()
        shown = self.browser.shown(wall) if self.browser is not None else None
        return wall, (self.time() if shown is None else min(shown, self.duration))

    def _anchor(self, seconds: float, playing: bool) -> float:
        seconds = float(np.clip(seconds, 0.0, self.duration))
        with self._lock:
            self._t0, self._c0, self.playing = seconds, self.clock(), bool(playing)
        return seconds

    # -- what the user does --------------------------------------------------------
    def play(self) -> float:
        self._keep_drawing()
        seconds = self._anchor(self.time(), True)
        self._apply(seconds)
        self._start_ticker()
        return seconds

    def pause(self) -> float:
        self._keep_drawing()
        seconds = self._anchor(self.time(), False)
        self._apply(seconds)
        self._show(seconds)
        return seconds

    def _keep_drawing(self) -> None:
        """Every view's page script (``workbench.ui.pageanimation``): Play and
        Pause only change an action's time scale, which moves nothing in a
        page whose render loop has stopped; the script starts it again."""
        for view in self.views:
            stage = getattr(view, "stage", None)
            if stage is not None and hasattr(stage, "page_animation"):
                stage.page_animation()

    def seek(self, seconds: float) -> float:
        """Every view to ``seconds`` (clamped to the clip), still playing if it was."""
        seconds = self._anchor(seconds, self.playing)
        self._apply(seconds)
        self._show(seconds)
        return seconds

    def set_duration(self, duration: float) -> None:
        """A new clip length: the slider's range, the time kept (clamped)."""
        now = self.time()
        with self._lock:
            self.duration = max(float(duration), 0.0)
        self._writing = True
        try:
            self.scrub.max = max(self.duration, 0.01)
        finally:
            self._writing = False
        self._anchor(min(now, self.duration), self.playing)

    # -- what follows it -----------------------------------------------------------
    def attach(self, view) -> None:
        """``view`` follows this playhead from now on (its action is put at the time)."""
        if view not in self.views:
            self.views.append(view)
        view.playhead = self
        self.sync(view)

    def sync(self, view) -> None:
        """Put one view (for example one that just made a new action) where the playhead is."""
        view.sync_to(self.playing, self.time())
        self._confirm()

    def followed_action(self):
        """The AnimationAction whose time the page reports: the first view's."""
        for view in self.views:
            action = getattr(getattr(view, "stage", None), "action", None)
            if action is not None:
                return action
        return None

    def _confirm(self) -> None:
        """Tell the page's clock that the kernel moved the views (after the moves were sent)."""
        action = self.followed_action()
        if action is None:
            return
        if self.browser is None:
            from workbench.ui.browserclock import BrowserClock

            self.browser = BrowserClock()
        self.browser.confirm(action)

    def add_cursor(self, figure):
        cursor = add_cursor(figure)
        self.cursors.append(cursor)
        cursor.x = np.full(2, self.time())
        return cursor

    def _apply(self, seconds: float) -> None:
        for view in self.views:
            view.sync_to(self.playing, seconds)
        self._confirm()
        for listener in self.listeners:
            listener(seconds)

    def _show(self, seconds: float) -> None:
        """Slider and cursors to ``seconds`` without seeking."""
        value = round(float(seconds), 2)
        with self._lock:
            self._written.append((self.clock(), value))
        self._writing = True
        try:
            self.scrub.value = value
        finally:
            self._writing = False
        for cursor in self.cursors:
            cursor.x = np.full(2, float(seconds))

    def _is_echo(self, value: float) -> bool:
        """Whether a slider value from the page is one the kernel wrote lately.

        The page's slider sends back what the kernel wrote, rounded its own way
        (0.22 comes back as 0.21999999999999997) and a round trip late, when
        the ticker has moved on: taken as the user's, it would seek every view
        back to where the clip was a moment ago, again and again while playing.
        """
        now = self.clock()
        with self._lock:
            return any(now - at < ECHO_WINDOW_S and abs(value - written) < ECHO_TOLERANCE
                       for at, written in self._written)

    def _on_scrub(self, change):
        if not self._writing and not self._is_echo(float(change["new"])):
            self.seek(change["new"])

    def tick(self) -> float:
        """Move the slider and cursors to the current time (the ticker calls it)."""
        seconds = self.time()
        self._show(seconds)
        for listener in self.listeners:
            listener(seconds)
        return seconds

    def _start_ticker(self):
        if self.tick_s is None or (self._ticker is not None and self._ticker.is_alive()):
            return
        self._stop.clear()

        def run():
            while self.playing and not self._stop.wait(self.tick_s):
                try:
                    self.tick()
                except Exception:  # a closed widget: stop following
                    return

        self._ticker = threading.Thread(target=run, name="playhead", daemon=True)
        self._ticker.start()

    def close(self):
        self._stop.set()
