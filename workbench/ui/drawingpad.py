"""A drawing pad: a gesture drawn with a mouse, a pen or a finger.

Pen down to pen up is one stroke (pixels and seconds); ``on_down`` is called
at pen down (the Live step notes the clip time there, as at a remote's B
press) and ``on_stroke(xy, t)`` at pen up, with ``xy`` (n, 2) pixels (x right,
y down) and ``t`` (n,) seconds from pen down.
``workbench.capture.sources.drawing_to_recording`` turns a stroke into the
accelerometer recording of a remote moved along it. The Record and Live steps
share this pad.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["DrawingPad", "PAD_SIZE"]

PAD_SIZE = (420, 300)
STROKE_COLOR = "#d9480f"


class DrawingPad:
    """An ipycanvas Canvas (``canvas``) that reports strokes.

    on_stroke : called with (xy (n, 2), t (n,)) at pen up
    on_down : called with no argument at pen down, optional
    clock : seconds, monotonic (replaceable in tests)
    """

    def __init__(self, on_stroke, on_down=None, *, size=PAD_SIZE, clock=time.monotonic):
        from ipycanvas import Canvas

        self.on_stroke, self.on_down, self.clock = on_stroke, on_down, clock
        self.canvas = Canvas(width=int(size[0]), height=int(size[1]), layout={"border": "1px solid #999"})
        self._stroke: list = []
        self._t0 = None
        canvas = self.canvas
        canvas.on_mouse_down(self.down)
        canvas.on_mouse_move(self.move)
        canvas.on_mouse_up(self.up)
        canvas.on_touch_start(lambda touches: self.down(*touches[0]))
        canvas.on_touch_move(lambda touches: self.move(*touches[0]))
        canvas.on_touch_end(lambda touches: self.up(*touches[0]))

    @property
    def drawing(self) -> bool:
        return self._t0 is not None

    def down(self, x, y):
        self._stroke = [(float(x), float(y), 0.0)]
        self._t0 = self.clock()
        self.canvas.clear()
        self.canvas.stroke_style = STROKE_COLOR
        self.canvas.line_width = 4
        if self.on_down is not None:
            self.on_down()

    def move(self, x, y):
        if self._t0 is None:
            return
        last = self._stroke[-1]
        self._stroke.append((float(x), float(y), self.clock() - self._t0))
        self.canvas.stroke_line(last[0], last[1], x, y)

    def up(self, x, y):
        if self._t0 is None:
            return
        self._stroke.append((float(x), float(y), self.clock() - self._t0))
        self._t0 = None
        stroke = np.array(self._stroke, dtype=np.float64)
        return self.on_stroke(stroke[:, :2], stroke[:, 2])
