"""A gesture recording: the accelerometer stream between button press and release.

Glossary (shapes)
-----------------
n   number of samples
t   (n,) float64, seconds from the first sample, strictly increasing
accel (n, 3) float64, acceleration in g in the remote's own frame (x, y, z)
buttons (n,) int64, the remote's button bit mask at each sample (0 when unknown)

Every source (a Wii Remote, a replayed file, the simulated remote, the drawing
pad) produces this same object. File I/O lives in ``workbench.capture.io``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
        The gesture's name, for example ``"swipe_right"``.
    source : str
        ``"wiimote"``, ``"replay"``, ``"simulated"``, ``"drawing"`` or ``"dataset"``.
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
