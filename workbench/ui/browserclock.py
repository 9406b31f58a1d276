"""What the browser shows: the clip time of a three.js AnimationAction, as
reported by the page itself.

The browser plays an AnimationAction on its own, and the kernel cannot compute
what it shows from its own clock: a time the kernel sends is applied a message
latency later, and a three.js action then adds the whole time since the last
frame the page drew (up to a second with software WebGL on a loaded machine)
to the new time. So the page says: a few lines of JavaScript (an anywidget,
no build step) look at the action on every animation frame and send, whenever
what it shows stops following its last report (a new time, a pause, a new
action) and every two seconds while it plays, the pair

    (time, wall)  =  (action.time, the wall clock of the frame that computed it)

with its time scale and the clip's duration. The browser shows

    t(w) = (time + (w - wall) * scale) mod duration

at every wall-clock instant ``w`` until its next report: three.js advances
the action by the frame clock's own wall-clock deltas, so this is exact up to
the frame the page draws. Reports carry the ``epoch`` the kernel last gave
(one per move the kernel sent), so the kernel can tell a report that already
shows its latest move from one sent before the page applied it.

The widget is never displayed; it lives as a model in the page.
"""

from __future__ import annotations

import threading
import time as _time
from collections import deque
from dataclasses import dataclass

import anywidget
import traitlets
from ipywidgets import Widget, widget_serialization

__all__ = ["BrowserClock", "Report"]

_PREFIX = "IPY_MODEL_"

_ESM = r"""
const PREFIX = "IPY_MODEL_";
const HEARTBEAT_MS = 2000;

function circular(a, b, period) {
    if (!(period > 0)) return Math.abs(a - b);
    const d = (((a - b) % period) + period) % period;
    return Math.min(d, period - d);
}

export default {
    initialize({ model }) {
        let ref = null, action = null, last = null, stopped = false;
        const follow = async () => {
            const wanted = model.get("action");
            ref = wanted; action = null; last = null;
            if (!wanted) return;
            try {
                const found = await model.widget_manager.get_model(wanted.slice(PREFIX.length));
                if (found.initPromise) await found.initPromise;
                if (ref === wanted) action = found;
            } catch (error) { /* a closed widget: nothing to follow */ }
        };
        const check = () => {
            if (!action || !action.obj || !action.timer) return;
            const a = action.obj, mixer = a.getMixer();
            const scale = a.isRunning() ? a.timeScale * mixer.timeScale : 0;
            const duration = a.getClip().duration;
            const wall = performance.timeOrigin + action.timer.oldTime;
            const now = performance.timeOrigin + performance.now();
            const epoch = model.get("epoch");
            if (last && last.ref === ref && last.epoch === epoch && last.scale === scale &&
                    (scale === 0 || now - last.sent < HEARTBEAT_MS)) {
                const predicted = last.time + (wall - last.wall) / 1000 * scale;
                if (circular(predicted, a.time, duration) < 0.002) return;
            }
            last = {ref, epoch, scale, time: a.time, wall, sent: now};
            model.send({action: ref.slice(PREFIX.length), epoch, time: a.time, wall, scale, duration});
        };
        const tick = () => {
            if (stopped) return;
            try { check(); } catch (error) { /* the action is being replaced */ }
            requestAnimationFrame(tick);
        };
        model.on("change:action", follow);
        follow();
        requestAnimationFrame(tick);
        return () => { stopped = true; };
    },
};
"""


@dataclass(frozen=True)
class Report:
    """One report of the page: action ``time`` (s) at ``wall`` (time.time()
    seconds), advancing ``scale`` clip seconds per second, looping at
    ``duration``; ``epoch`` the kernel's count of moves when it was sent."""

    action: str
    epoch: int
    time: float
    wall: float
    scale: float
    duration: float

    def at(self, wall: float) -> float:
        t = self.time + (float(wall) - self.wall) * self.scale
        return float(t % self.duration) if self.duration > 0 else float(t)


class BrowserClock(anywidget.AnyWidget):
    """The page's reports on the AnimationAction ``action``.

    ``confirm(action)`` is called by the kernel after it sent a move (new
    time, play, pause, a new action); ``report()`` is the latest report,
    ``shown(wall)`` the time the page showed at a wall-clock instant (from the
    report that was in force then), ``current()`` the latest report if it
    already shows the kernel's latest move, else None.
    """

    _esm = _ESM
    action = traitlets.Instance(Widget, allow_none=True).tag(sync=True, **widget_serialization)
    epoch = traitlets.Int(0).tag(sync=True)

    def __init__(self, history: int = 256, **kwargs):
        super().__init__(**kwargs)
        self._lock = threading.Lock()
        self._reports: deque[Report] = deque(maxlen=history)
        self._sent_epoch = 0
        self.received = 0  # reports received (a page that reports every frame would show here)
        self.on_msg(self._on_report)

    def confirm(self, action) -> int:
        """The kernel moved ``action`` (or replaced the followed action by it)."""
        with self._lock:
            self._sent_epoch += 1
            epoch = self._sent_epoch
        with self.hold_sync():
            if self.action is not action:
                self.action = action
            self.epoch = epoch
        return epoch

    def _on_report(self, _widget, content, _buffers):
        try:
            report = Report(str(content["action"]), int(content["epoch"]), float(content["time"]),
                            float(content["wall"]) / 1000.0, float(content["scale"]),
                            float(content["duration"]))
        except (KeyError, TypeError, ValueError):
            return  # not a report of this page script
        with self._lock:
            self._reports.append(report)
            self.received += 1

    def report(self) -> Report | None:
        with self._lock:
            return self._reports[-1] if self._reports else None

    def current(self) -> Report | None:
        """The latest report, if it is about the followed action and already
        shows the kernel's latest move."""
        with self._lock:
            if not self._reports or self.action is None:
                return None
            latest = self._reports[-1]
            if latest.epoch != self._sent_epoch or latest.action != self.action.model_id:
                return None
            return latest

    def shown(self, wall: float | None = None) -> float | None:
        """Clip time the page showed at ``wall`` (time.time() seconds, default
        now): from the last report made at or before it; None without one."""
        wall = _time.time() if wall is None else float(wall)
        with self._lock:
            before = [r for r in self._reports if r.wall <= wall]
            report = before[-1] if before else None
        return None if report is None else report.at(wall)
