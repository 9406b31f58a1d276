"""Chromium as the phone: the phone page opened in a Playwright context whose
motion sensors are emulated (the Chrome DevTools Protocol's sensor override,
``Emulation.setSensorOverrideReadings``), so the page's own ``devicemotion``
listener receives the accelerations a script sets, through the browser's sensor
pipeline, and the page's own button is pressed with the mouse.

Scripted motions are hand trajectories along the phone's axes (metres), whose
second derivative plus gravity is what the accelerometer reads
(``accelerationIncludingGravity``, m/s^2, phone flat and screen up: gravity on +z).
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.80665
# The emulated sensors devicemotion needs in Chromium: it fires once all of them have readings.
SENSORS = ("accelerometer", "linear-acceleration", "gravity", "gyroscope")
STEP_S = 0.008   # how often the script sets a reading (Chromium fires devicemotion at 60 Hz)


@dataclass(frozen=True)
class Motion:
    """A hand movement of ``duration_s``: ``accel(s)`` m/s^2 (3,) in the phone's frame
    for s in [0, 1] of the movement, without gravity; ``displacement_m`` its size."""

    name: str
    duration_s: float
    displacement_m: float
    axis: int
    kind: str  # "minimum-jerk" (there) or "out-and-back" (there and back)

    def accel(self, s: float) -> np.ndarray:
        d, T = self.displacement_m, self.duration_s
        s = min(max(s, 0.0), 1.0)
        if self.kind == "minimum-jerk":   # x = d (10 s^3 - 15 s^4 + 6 s^5)
            value = d / T**2 * (60 * s - 180 * s**2 + 120 * s**3)
        else:                             # x = d (1 - cos 2 pi s) / 2
            value = d / 2 * (2 * math.pi / T) ** 2 * math.cos(2 * math.pi * s)
        out = np.zeros(3)
        out[self.axis] = value
        return out


SWIPE = Motion("swipe", 0.8, 0.40, 0, "minimum-jerk")
LIFT = Motion("lift", 0.7, 0.30, 2, "minimum-jerk")
PUSH = Motion("push", 0.9, 0.25, 1, "out-and-back")


@dataclass
class Performance:
    """What the script did: wall times (time.monotonic) of the press and the release,
    and every reading set, as (time, ax, ay, az) rows in m/s^2 with gravity."""

    pressed_at: float = 0.0
    released_at: float = 0.0
    moved_at: float = 0.0
    readings: list = field(default_factory=list)


class ScriptedPhone:
    """The phone page in a Chromium context with emulated motion sensors."""

    def __init__(self, context, page, cdp):
        self.context, self.page, self.cdp = context, page, cdp

    def set_reading(self, accel_ms2) -> None:
        x, y, z = (float(v) for v in accel_ms2)
        self.cdp.send("Emulation.setSensorOverrideReadings",
                      {"type": "accelerometer", "reading": {"xyz": {"x": x, "y": y, "z": z}}})

    def rest(self, seconds: float, performance: Performance | None = None) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.set_reading((0.0, 0.0, GRAVITY))
            if performance is not None:
                performance.readings.append((time.monotonic(), 0.0, 0.0, GRAVITY))
            time.sleep(STEP_S)

    def state(self) -> dict:
        return self.page.evaluate("window.__workbenchRemote.state()")

    def status(self) -> str:
        return self.page.locator("#status").text_content()

    def start_sensing(self) -> None:
        """The first tap: the page asks for motion access (granted here) and starts listening."""
        self.page.locator("#hold").click()
        self.rest(0.3)
        assert self.state()["sensing"], self.status()

    def perform(self, motion: Motion, *, still_before_s: float = 0.7, hold_lead_s: float = 0.25,
                hold_tail_s: float = 0.25, still_after_s: float = 0.7, while_held=None) -> Performance:
        """Rest, press the page's button, wait, move, wait, release, rest;
        ``while_held()`` is called after the movement, before the release."""
        performance = Performance()
        box = self.page.locator("#hold").bounding_box()
        self.page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        self.rest(still_before_s, performance)
        self.page.mouse.down()
        performance.pressed_at = time.monotonic()
        self.rest(hold_lead_s, performance)
        start = performance.moved_at = time.monotonic()
        while True:
            now = time.monotonic()
            s = (now - start) / motion.duration_s
            if s > 1:
                break
            reading = motion.accel(s) + np.array([0.0, 0.0, GRAVITY])
            self.set_reading(reading)
            performance.readings.append((now, *reading))
            time.sleep(STEP_S)
        self.rest(hold_tail_s, performance)
        if while_held is not None:
            while_held()
        self.page.mouse.up()
        performance.released_at = time.monotonic()
        self.rest(still_after_s, performance)
        return performance


@contextmanager
def scripted_phone(browser, url: str, width: int = 390, height: int = 844):
    """Open ``url`` (the phone page) in a fresh phone-sized context with emulated sensors."""
    context = browser.new_context(ignore_https_errors=True, viewport={"width": width, "height": height},
                                  device_scale_factor=2, is_mobile=True, has_touch=True)
    try:
        context.grant_permissions(["accelerometer", "gyroscope"])
        page = context.new_page()
        errors = []
        page.on("pageerror", lambda error: errors.append(str(error)))
        cdp = context.new_cdp_session(page)
        for sensor in SENSORS:
            cdp.send("Emulation.setSensorOverrideEnabled", {"enabled": True, "type": sensor})
        for sensor, xyz in (("accelerometer", (0, 0, GRAVITY)), ("gravity", (0, 0, GRAVITY)),
                            ("linear-acceleration", (0, 0, 0)), ("gyroscope", (0, 0, 0))):
            cdp.send("Emulation.setSensorOverrideReadings",
                     {"type": sensor, "reading": {"xyz": dict(zip("xyz", map(float, xyz)))}})
        page.goto(url)
        page.wait_for_function("() => window.__workbenchRemote && window.__workbenchRemote.state().connected",
                               timeout=15_000)
        phone = ScriptedPhone(context, page, cdp)
        phone.errors = errors
        yield phone
    finally:
        context.close()
