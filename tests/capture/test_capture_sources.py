"""Replay, simulated and Wii Remote sources, and strokes from the drawing pad."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest

from workbench.capture.fakeremote import FakeHidBackend, FakeRemote, Faults
from workbench.capture.io import save_recording
from workbench.capture.measure import measure
from workbench.capture.recording import BUTTON_A, BUTTON_B
from workbench.capture.simulated import simulate_gesture, simulate_stream
from workbench.capture.sources import (
    ReplaySource, SimulatedSource, WiimoteSource, drawing_to_recording,
)


def test_simulated_source_runs_the_driver_and_gives_the_simulated_stream():
    expected = simulate_gesture("circle", seed=3)
    seen = []
    source = SimulatedSource("circle", seed=3, realtime=False)
    recording = source.record(on_sample=seen.append, timeout=10)
    np.testing.assert_array_equal(recording.accel, expected.accel)
    np.testing.assert_array_equal(recording.buttons, expected.buttons)
    np.testing.assert_allclose(recording.t, expected.t, atol=1e-9)
    assert recording.label == "circle" and recording.source == "simulated"
    assert recording.calibration == expected.calibration and recording.rate == 100.0
    assert len(seen) == source.samples.qsize() == expected.n_samples
    # The driver really talked to the fake remote.
    assert source.remote.written[:3] == [bytes.fromhex("17 00 00 00 16 00 0a"),
                                         bytes.fromhex("11 10"), bytes.fromhex("12 04 31")]
    assert recording.metadata["stats"]["samples"] == expected.n_samples


def test_simulated_source_survives_faults():
    expected = simulate_gesture("push", seed=1)
    faults = Faults(status_at=(20, 70), foreign_replies_at=(50,), write_failures=2)
    recording = SimulatedSource("push", seed=1, realtime=False, faults=faults,
                                label="my push").record(timeout=10)
    np.testing.assert_array_equal(recording.accel, expected.accel)
    assert recording.label == "my push" and recording.metadata["stats"]["status_reports"] == 2


def test_replay_source_fast_and_at_real_rate(tmp_path):
    original = simulate_gesture("swipe_up", seed=2)
    path = save_recording(original, tmp_path / "up.csv")
    seen = []
    replayed = ReplaySource(path, realtime=False).record(on_sample=seen.append)
    assert replayed.source == "replay" and replayed.label == "swipe_up"
    assert replayed.metadata["replayed_from"] == str(path)
    assert replayed.metadata["original_source"] == "simulated"
    np.testing.assert_allclose(replayed.accel, original.accel, atol=1e-4)
    assert [s.t for s in seen] == replayed.t.tolist()
    assert [s.buttons for s in seen] == replayed.buttons.tolist()
    # At its real rate (here 5x faster to keep the test short) it takes its duration.
    begin = time.monotonic()
    ReplaySource(original, speed=5.0, label="up").record()
    elapsed = time.monotonic() - begin
    assert original.t[-1] / 5.0 * 0.9 <= elapsed < original.t[-1] / 5.0 + 2.0  # a busy machine


def test_replay_stop_early():
    original = simulate_gesture("circle")
    source = ReplaySource(original, realtime=True).start()
    deadline = time.monotonic() + 5
    while source.samples.qsize() < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    partial = source.stop()
    assert 3 <= partial.n_samples < original.n_samples
    np.testing.assert_array_equal(partial.accel, original.accel[:partial.n_samples])
    with pytest.raises(RuntimeError, match="already started"):
        source.start()
    with pytest.raises(ValueError, match="speed"):
        ReplaySource(original, speed=0)


def test_wiimote_source_through_the_hidapi_surface():
    stream = simulate_stream("shake", seed=5)
    remote = FakeRemote(stream.raw, stream.buttons)
    source = WiimoteSource(backend=FakeHidBackend([remote]), label="shake", clock=remote.now,
                           pre_roll_s=0.3, post_roll_s=0.2)
    recording = source.record(timeout=10)
    first, stop = recording.press_window()
    assert first == 30 and recording.n_samples - stop == 20   # 0.3 s before, 0.2 s after
    assert recording.pressed().sum() == int((stream.buttons == BUTTON_B).sum())
    assert recording.source == "wiimote" and recording.label == "shake"
    with pytest.raises(OSError, match="no Wii Remote found"):
        WiimoteSource(backend=FakeHidBackend([])).record(timeout=1)


def test_wiimote_source_timeout_stops_the_thread_before_closing():
    idle = FakeRemote(realtime=True)           # at rest, nobody presses B
    source = WiimoteSource(backend=FakeHidBackend([idle]), clock=idle.now)
    with pytest.raises(TimeoutError, match="no complete order within 0.1 s"):
        source.record(timeout=0.1)
    assert not source._recorder._thread.is_alive()


def test_simulated_source_whose_b_never_shows_ends_with_its_stream():
    # The stream holds A where the gesture holds B: the recorder, waiting for B, is
    # told once the stream and a second more have passed on the remote's clock.
    source = SimulatedSource("push", realtime=False)
    stream = source.stream
    source.stream = replace(stream, buttons=np.where(stream.buttons != 0, BUTTON_A, 0))
    seconds = stream.raw.shape[0] / stream.rate + 1.0
    started = time.monotonic()
    with pytest.raises(TimeoutError, match=f"B was not pressed within {seconds} s"):
        source.record(timeout=60)
    assert time.monotonic() - started < 30
    assert not source._recorder._thread.is_alive()


def test_drawing_a_stroke_gives_its_size():
    # 500 pixels to the right in 0.5 s, pointer events every ~16 ms, a little jitter.
    rng = np.random.default_rng(0)
    t = np.cumsum(np.full(32, 0.016)) + rng.uniform(-0.002, 0.002, 32)
    t -= t[0]
    x = 500 * (t / t[-1]) ** 2 * (3 - 2 * t / t[-1])
    xy = np.column_stack([100 + x, 300 + rng.normal(0, 1.0, 32)])
    recording = drawing_to_recording(xy, t, label="swipe_right", pixels_per_meter=1000)
    assert recording.source == "drawing" and recording.label == "swipe_right"
    first, stop = recording.press_window()
    assert first > 20 and recording.n_samples - stop > 20
    result = measure(recording)
    assert result.displacement_m == pytest.approx(0.5, rel=0.05)
    assert result.net_displacement_m[0] > 0.45           # to the right, in the remote's x
    np.testing.assert_allclose(recording.accel[:first].mean(axis=0), [0, 0, 1], atol=0.02)
    # Upwards on the screen is up for the remote.
    up = drawing_to_recording([[0, 400], [0, 100]], [0.0, 0.4], pixels_per_meter=1000)
    assert measure(up).net_displacement_m[2] > 0.25


@pytest.mark.parametrize("xy, t, words", [
    (np.zeros((3, 3)), [0, 1, 2], "shape"),
    ([[0, 0], [1, 1]], [0.0, 0.001], "at least two points"),
    ([[0, 0], [1, 1], [2, 2]], [0.0, 0.5, 0.2], "must not decrease"),
    ([[0, 0], [np.nan, 1]], [0.0, 0.5], "non-finite"),
])
def test_drawing_errors(xy, t, words):
    with pytest.raises(ValueError, match=words):
        drawing_to_recording(xy, t)
