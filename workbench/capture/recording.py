"""A gesture recording: the accelerometer stream between button press and release.

Glossary (shapes)
-----------------
n   number of samples
t   (n,) float64, seconds from the first sample, strictly increasing
accel (n, 3) float64, acceleration in g in the remote's own frame (x, y, z)
buttons (n,) int64, the remote's button bit mask at each sample (0 when unknown)

The button mask is the Wii Remote's two button bytes as one 16-bit number,
``B1 << 8 | B2`` with the accelerometer bits masked off (``& 0x1F9F``); the
constants below name its bits. Holding B delimits the "order" (paper section
4.2): the samples where B is down are the gesture, the ones around it are the
remote at rest, which the measurement uses to find gravity.

Every source (a Wii Remote, a replayed file, the simulated remote, the drawing
pad) produces this same object. File I/O lives in ``workbench.capture.io``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Button bits of the 16-bit mask (B1 << 8 | B2), as the Wii Remote reports them.
BUTTON_LEFT = 0x0100
BUTTON_RIGHT = 0x0200
BUTTON_DOWN = 0x0400
BUTTON_UP = 0x0800
BUTTON_PLUS = 0x1000
BUTTON_TWO = 0x0001
BUTTON_ONE = 0x0002
BUTTON_B = 0x0004
BUTTON_A = 0x0008
BUTTON_MINUS = 0x0010
BUTTON_HOME = 0x0080
BUTTON_MASK = 0x1F9F
BUTTON_NAMES = {
    BUTTON_LEFT: "left", BUTTON_RIGHT: "right", BUTTON_DOWN: "down", BUTTON_UP: "up",
    BUTTON_PLUS: "plus", BUTTON_TWO: "two", BUTTON_ONE: "one", BUTTON_B: "B",
    BUTTON_A: "A", BUTTON_MINUS: "minus", BUTTON_HOME: "home",
}


@dataclass(frozen=True, eq=False)
class Recording:
    """One gesture recording.

    Parameters
    ----------
    t : array, shape (n,)
        Sample times in seconds, strictly increasing.
    accel : array, shape (n, 3)
        Acceleration in g (gravity included), in the device's frame.
    buttons : array, shape (n,), optional
        Button bit mask per sample; zeros when the source has no buttons.
    label : str or None
        The gesture's name, for example ``"swipe_right"``; it follows the label
        rule of ``workbench.storage.check_label`` (it becomes part of file names).
    source : str
        ``"wiimote"``, ``"joycon"``, ``"replay"``, ``"simulated"``, ``"drawing"`` or
        ``"dataset"``.
    device : str
        A human-readable device name (``"Nintendo RVL-CNT-01"``, ``"simulated"``).
    calibration : dict or None
        What turned raw counts into g: ``{"zero": [x, y, z], "one_g": [x, y, z],
        "origin": "eeprom-0x16" | "eeprom-0x20" | "defaults"}``.
    rate : float
        Nominal sample rate in Hz.
    metadata : dict
        Anything else worth keeping (seed, trajectory parameters, user).
    """

    t: np.ndarray
    accel: np.ndarray
    buttons: np.ndarray | None = None
    label: str | None = None
    source: str = "unknown"
    device: str = ""
    calibration: dict | None = None
    rate: float = 100.0
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        t = np.asarray(self.t, dtype=np.float64).reshape(-1)
        accel = np.asarray(self.accel, dtype=np.float64)
        if accel.ndim != 2 or accel.shape[1] != 3 or accel.shape[0] != t.shape[0]:
            raise ValueError(
                f"accel must have shape (n, 3) with n = len(t) = {t.shape[0]}, got {accel.shape}")
        buttons = (np.zeros(t.shape[0], dtype=np.int64) if self.buttons is None
                   else np.asarray(self.buttons, dtype=np.int64).reshape(-1))
        if buttons.shape != t.shape:
            raise ValueError(f"buttons must have shape ({t.shape[0]},), got {buttons.shape}")
        if self.label is not None:
            from workbench.storage import check_label

            check_label(self.label)
        for name, value in (("t", t), ("accel", accel), ("buttons", buttons)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n_samples(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Frame count / rate, in seconds (the paper's duration of the order)."""
        return self.n_samples / float(self.rate)

    def with_label(self, label: str) -> "Recording":
        from dataclasses import replace

        return replace(self, label=label)

    def pressed(self, button: int = BUTTON_B) -> np.ndarray:
        """Boolean array, shape (n,): where ``button`` is held."""
        return (self.buttons & int(button)) != 0

    def press_window(self, button: int = BUTTON_B) -> tuple[int, int]:
        """``(first, stop)`` sample indices of the order: from the first sample
        with ``button`` held to one past the last one (the first press to the
        last release). The whole recording when the button never shows, as in
        files from sources without buttons.
        """
        held = np.flatnonzero(self.pressed(button))
        if held.size == 0:
            return 0, self.n_samples
        return int(held[0]), int(held[-1]) + 1

    def trimmed(self, button: int = BUTTON_B) -> "Recording":
        """A new recording holding only the press window (t restarts at 0)."""
        from dataclasses import replace

        first, stop = self.press_window(button)
        return replace(self, t=self.t[first:stop] - self.t[first], accel=self.accel[first:stop],
                       buttons=self.buttons[first:stop])
