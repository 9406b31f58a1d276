"""Where a gesture comes from: a Wii Remote, a replayed file, the simulated remote, a drawing.

Every source gives the same ``Recording``, and the live ones the same stream of
``workbench.capture.wiimote.Sample`` objects (``on_sample`` callback and a
``samples`` queue), so the UI plots a replay or a simulation exactly as it
plots a remote in the user's hand:

- ``ReplaySource(path_or_recording, realtime=True)`` plays a recording at the
  rate it was recorded (``realtime=False``: as fast as possible, for tests);
- ``SimulatedSource(gesture, seed=...)`` runs the simulated remote
  (``workbench.capture.simulated``) behind the fake HID device
  (``workbench.capture.fakeremote``), so the real driver and its B-delimited
  recorder do the work;
- ``WiimoteSource(path=None)`` records from a real remote, ``JoyConSource``
  from a Joy-Con;
- ``PhoneSource(server=None)`` from a phone's browser (``workbench.capture.phone``):
  hold the button on the phone page while moving;
- ``drawing_to_recording(xy, t, ...)`` turns a stroke drawn on the pad into
  the accelerometer stream a remote moving along it would give.

Each has ``record(on_sample=None) -> Recording`` (blocking) and
``start(on_sample=None)`` / ``wait()`` / ``stop() -> Recording`` (a background thread).
"""

from __future__ import annotations

import math
import queue
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from workbench.capture.recording import Recording
from workbench.storage import check_label


class _Source:
    """start / wait / stop / record around a ``_recorder`` made by ``_begin``."""

    def __init__(self):
        self.samples: queue.Queue = queue.Queue()
        self._recorder = None

    def _begin(self, on_sample):
        raise NotImplementedError

    def start(self, on_sample=None):
        if self._recorder is not None:
            raise RuntimeError(f"this {type(self).__name__} was already started")

        def forward(sample):
            self.samples.put(sample)
            if on_sample is not None:
                on_sample(sample)

        self._recorder = self._begin(forward)
        return self

    def wait(self, timeout: float | None = None) -> Recording:
        try:
            return self._recorder.wait(timeout)
        except TimeoutError:
            # Stop the thread before the device is closed under it.
            try:
                self._recorder.stop()
            except (ValueError, OSError):
                pass
            raise
        finally:
            self._end()

    def stop(self) -> Recording:
        try:
            return self._recorder.stop()
        finally:
            self._end()

    def record(self, on_sample=None, timeout: float | None = None) -> Recording:
        return self.start(on_sample).wait(timeout)

    def _end(self):
        pass


class _Replayer:
    """The thread of a ReplaySource (the same wait/stop surface as ButtonRecorder)."""

    def __init__(self, recording: Recording, on_sample, realtime: bool, speed: float):
        from workbench.capture.wiimote import Sample

        self.recording = recording
        self._stop = threading.Event()
        self._done = threading.Event()
        self._error = None
        self._sent = 0

        def run():
            start = time.monotonic()
            try:
                for index in range(recording.n_samples):
                    if self._stop.is_set():
                        break
                    if realtime:
                        delay = recording.t[index] / speed - (time.monotonic() - start)
                        if delay > 0 and self._stop.wait(delay):
                            break
                    on_sample(Sample(float(recording.t[index]),
                                     tuple(float(v) for v in recording.accel[index]),
                                     int(recording.buttons[index]), None))
                    self._sent = index + 1
            except BaseException as error:     # raised again in wait()/stop()
                self._error = error
            finally:
                self._done.set()

        self._thread = threading.Thread(target=run, name="replay", daemon=True)
        self._thread.start()

    def _result(self) -> Recording:
        if self._error is not None:
            raise self._error
        recording = self.recording
        if self._sent == recording.n_samples:
            return recording
        if self._sent == 0:
            raise ValueError("replay stopped before the first sample")
        return replace(recording, t=recording.t[:self._sent], accel=recording.accel[:self._sent],
                       buttons=recording.buttons[:self._sent])

    def wait(self, timeout=None) -> Recording:
        if not self._done.wait(timeout):
            raise TimeoutError(f"the replay did not finish within {timeout} s")
        return self._result()

    def stop(self) -> Recording:
        self._stop.set()
        self._thread.join()
        return self._result()


class ReplaySource(_Source):
    """Play a recording file (or Recording) as if it were being recorded now.

    realtime : True plays at the recording's own pace (``t``), divided by ``speed``;
        False sends every sample at once.
    label : overrides the recording's label.
    """

    def __init__(self, path_or_recording, *, realtime: bool = True, speed: float = 1.0,
                 label: str | None = None):
        super().__init__()
        if label is not None:
            check_label(label)
        if speed <= 0:
            raise ValueError("speed must be positive")
        if isinstance(path_or_recording, Recording):
            original, origin = path_or_recording, None
        else:
            from workbench.capture.io import load_recording

            origin = Path(path_or_recording)
            original = load_recording(origin)
        metadata = dict(original.metadata, replayed_from=str(origin) if origin else "memory",
                        original_source=original.source)
        self.recording = replace(original, source="replay", metadata=metadata,
                                 label=label if label is not None else original.label)
        self.realtime = realtime
        self.speed = float(speed)

    def _begin(self, on_sample):
        return _Replayer(self.recording, on_sample, self.realtime, self.speed)


class SimulatedSource(_Source):
    """The simulated remote behind the fake HID device, recorded by the real driver.

    Parameters as ``workbench.capture.simulated.simulate_gesture``; ``faults``
    (``fakeremote.Faults``) makes the fake remote misbehave; ``realtime`` streams
    at 100 Hz on the wall clock (False: as fast as possible, same result).
    The recording holds exactly the simulated stream: rest, press, gesture,
    release, rest.
    """

    def __init__(self, gesture: str, *, seed: int = 0, speed: float = 1.0, size: float = 1.0,
                 tilt_deg: float = 0.0, realtime: bool = True, label: str | None = None,
                 faults=None, noise_g: float | None = None):
        from workbench.capture.simulated import DEFAULT_NOISE_G, simulate_stream

        super().__init__()
        self.gesture = gesture
        self.stream = simulate_stream(gesture, seed=seed, speed=speed, size=size,
                                      tilt_deg=tilt_deg,
                                      noise_g=DEFAULT_NOISE_G if noise_g is None else noise_g)
        self.label = gesture if label is None else check_label(label)
        self.realtime = realtime
        self.faults = faults
        self.remote = None
        self.wiimote = None

    def _begin(self, on_sample):
        from workbench.capture.fakeremote import FakeHidBackend, FakeRemote
        from workbench.capture.simulated import SIMULATED_DEVICE
        from workbench.capture.wiimote import ButtonRecorder, Wiimote

        stream = self.stream
        held = np.flatnonzero(stream.buttons)
        press, release = int(held[0]), int(held[-1]) + 1
        self.remote = FakeRemote(stream.raw, stream.buttons, rate=stream.rate,
                                 faults=self.faults, realtime=self.realtime)
        self.wiimote = Wiimote.open(backend=FakeHidBackend([self.remote]), clock=self.remote.now)
        # After its stream the remote lies at rest with no button held for ever: a
        # press not seen by then (plus a second for the start-up) will never come, and
        # the recorder says so instead of waiting without end.
        recorder = ButtonRecorder(
            self.wiimote, on_sample=on_sample, label=self.label, pre_roll_s=press / stream.rate,
            post_roll_s=(stream.raw.shape[0] - release) / stream.rate, source="simulated",
            device=SIMULATED_DEVICE, metadata=stream.metadata, rate=stream.rate,
            max_wait_s=stream.raw.shape[0] / stream.rate + 1.0)
        return recorder.start()

    def _end(self):
        if self.wiimote is not None:
            self.wiimote.close()


class WiimoteSource(_Source):
    """A real Wii Remote: hold B while moving, release it to end.

    path : the hidraw path (default: the first remote found); backend : the
    hidapi module (default ``wiimote.hid_backend()``); the other options go to
    the driver (``clock``, ``read_timeout_ms``, ...).
    """

    source_name = "wiimote"

    @staticmethod
    def _driver():
        from workbench.capture.wiimote import Wiimote

        return Wiimote, 100.0

    def __init__(self, path=None, *, backend=None, label: str | None = None,
                 pre_roll_s: float = 0.5, post_roll_s: float = 0.4,
                 max_wait_s: float | None = None, **driver_options):
        super().__init__()
        self.path = path
        self.backend = backend
        self.label = None if label is None else check_label(label)
        self.recorder_options = {"pre_roll_s": pre_roll_s, "post_roll_s": post_roll_s,
                                 "max_wait_s": max_wait_s}
        self.driver_options = driver_options
        self.controller = None

    def _begin(self, on_sample):
        from workbench.capture.wiimote import ButtonRecorder

        driver, rate = self._driver()
        self.controller = driver.open(self.path, backend=self.backend, **self.driver_options)
        return ButtonRecorder(self.controller, on_sample=on_sample, label=self.label,
                              source=self.source_name, rate=rate,
                              **self.recorder_options).start()

    def _end(self):
        if self.controller is not None:
            self.controller.close()


class JoyConSource(WiimoteSource):
    """A Nintendo Joy-Con or Pro Controller (``workbench.capture.joycon``): hold B
    (or a shoulder trigger) while moving; 200 samples per second."""

    source_name = "joycon"

    @staticmethod
    def _driver():
        from workbench.capture.joycon import NOMINAL_RATE, JoyCon

        return JoyCon, NOMINAL_RATE


class PhoneSource(_Source):
    """A phone as the remote: its browser streams the accelerometer to a
    ``phone.PhoneServer``; the order is what happens while the page's button is held.

    server : a running (or not yet started) PhoneServer to record from, which
        the source leaves running; without one, the source makes its own on
        ``host``/``port`` (default: the local network address, a free port),
        started by ``open()`` or ``start()`` and stopped when the recording ends.
    """

    def __init__(self, server=None, *, host: str | None = None, port: int = 0,
                 label: str | None = None, certificate_folder=None):
        from workbench.capture.phone import PhoneServer

        super().__init__()
        self.label = None if label is None else check_label(label)
        self.owns_server = server is None
        self.server = server if server is not None else PhoneServer(
            host, port, certificate_folder=certificate_folder)

    def open(self) -> str:
        """Start the server if it is not running; the URL the phone opens."""
        self.server.start()
        return self.server.url

    def _begin(self, on_sample):
        from workbench.capture.phone import PhoneRecorder

        self.open()
        return PhoneRecorder(self.server, on_sample=on_sample, label=self.label).start()

    def _end(self):
        if self.owns_server:
            self.server.stop()


def drawing_to_recording(xy, t, *, label: str | None = None, pixels_per_meter: float = 1000.0,
                         rate: float = 100.0, rest_s: float = 0.4, tilt_deg: float = 0.0,
                         noise_g: float = 0.0, seed: int = 0, smoothing_s: float = 0.03
                         ) -> Recording:
    """A stroke drawn on the pad -> the accelerometer stream of a remote moved along it.

    Parameters
    ----------
    xy : array, shape (n, 2)
        Pointer positions in pixels (x right, y down, as on a canvas).
    t : array, shape (n,)
        Their times in seconds, non-decreasing (repeated times keep the last point).
    pixels_per_meter : how many pixels stand for a metre of hand movement
        (1000: a 600-pixel pad is a 60 cm arm swing).
    rest_s : the remote at rest before and after the stroke (B held over the stroke).
    smoothing_s : the hand's inertia; a Gaussian of this width (s) smooths the
        path before it is differentiated twice.

    The pad is the plane in front of the user (x right, z up); the stroke is
    resampled at ``rate``, smoothed, differentiated twice, given gravity and
    quantised like the simulated remote (``noise_g`` adds sensor noise).
    """
    from scipy.ndimage import gaussian_filter1d

    from workbench.capture.simulated import (
        Trajectory, rotation_y, stream_from_trajectory, stream_to_recording,
    )

    xy = np.asarray(xy, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] != t.shape[0]:
        raise ValueError(f"xy must have shape (n, 2) with n = len(t) = {t.shape[0]}, "
                         f"got {xy.shape}")
    if not (np.all(np.isfinite(xy)) and np.all(np.isfinite(t))):
        raise ValueError("the stroke has non-finite points or times")
    if np.any(np.diff(t) < 0):
        raise ValueError("stroke times must not decrease")
    if pixels_per_meter <= 0 or rate <= 0:
        raise ValueError("pixels_per_meter and rate must be positive")
    keep = np.append(np.diff(t) > 0, True)
    xy, t = xy[keep], t[keep]
    if t.shape[0] < 2 or t[-1] - t[0] < 2.0 / rate:
        raise ValueError(f"a stroke needs at least two points over {2.0 / rate:g} s; "
                         f"got {t.shape[0]} point(s) over {t[-1] - t[0]:g} s")
    grid = np.arange(0.0, t[-1] - t[0] + 0.5 / rate, 1.0 / rate) + t[0]
    stroke = np.zeros((grid.shape[0], 3))
    stroke[:, 0] = np.interp(grid, t, xy[:, 0] - xy[0, 0]) / pixels_per_meter
    stroke[:, 2] = -np.interp(grid, t, xy[:, 1] - xy[0, 1]) / pixels_per_meter
    n_rest = max(int(round(rest_s * rate)), 1)
    positions = np.concatenate([np.repeat(stroke[:1], n_rest, 0), stroke,
                                np.repeat(stroke[-1:], n_rest, 0)])
    sigma = smoothing_s * rate
    if sigma > 0:
        positions = gaussian_filter1d(positions, sigma, axis=0, mode="nearest")
    margin = min(int(math.ceil(3 * sigma)), n_rest - 1) if sigma > 0 else 0
    rotations = rotation_y(np.full(positions.shape[0], math.radians(tilt_deg)))
    trajectory = Trajectory(positions, rotations, n_rest - margin,
                            n_rest + stroke.shape[0] + margin, float(rate),
                            {"pixels_per_meter": float(pixels_per_meter),
                             "stroke_points": int(xy.shape[0]),
                             "stroke_duration_s": float(t[-1] - t[0]),
                             "tilt_deg": float(tilt_deg)})
    recording = stream_to_recording(stream_from_trajectory(trajectory, seed=seed,
                                                           noise_g=noise_g), label)
    return replace(recording, source="drawing", device="drawing pad")
