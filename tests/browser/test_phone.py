"""Chromium as the phone (tests/browser/phone.py): scripted motions fed through
the browser's emulated motion sensors into the real phone page, served by the
real PhoneServer on 127.0.0.1, arrive as recordings of the right length, rate
and accelerations; ``workbench measure`` finds the scripted size; three
gestures performed twice are told apart by a recogniser trained on the first
of each; ``workbench record --source phone`` writes what the phone did."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from workbench.capture import io as capture_io
from workbench.capture.phone import PhoneServer
from workbench.capture.sources import PhoneSource

from .phone import GRAVITY, LIFT, PUSH, SWIPE, scripted_phone

pytestmark = pytest.mark.browser

PROJECT_ROOT = Path(__file__).resolve().parents[2]
PRECISION_G = 0.05 / GRAVITY + 1e-6  # half of Chromium's 0.1 m/s^2 reading step


@pytest.fixture(scope="module")
def phone_server(tmp_path_factory, browser_available):
    with PhoneServer("127.0.0.1", certificate_folder=tmp_path_factory.mktemp("cert")) as server:
        yield server


@pytest.fixture(scope="module")
def phone(browser, phone_server):
    with scripted_phone(browser, phone_server.url) as scripted:
        scripted.start_sensing()
        yield scripted
        assert not scripted.errors


def record(phone, server, motion, label):
    source = PhoneSource(server, label=label)
    source.start()
    phone.rest(0.2)
    performance = phone.perform(motion)
    return source.wait(timeout=20), performance


def measure_json(path: Path) -> dict:
    result = subprocess.run([sys.executable, "-m", "workbench", "measure", str(path), "--json"],
                            capture_output=True, text=True, timeout=120, cwd=PROJECT_ROOT,
                            env={**os.environ, "PYTHONPATH": str(PROJECT_ROOT)})
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_a_scripted_swipe_arrives_faithfully(phone, phone_server, tmp_path, artifacts):
    recording, performance = record(phone, phone_server, SWIPE, "swipe")
    assert recording.source == "phone" and recording.rate == 100.0
    assert recording.device.startswith("phone (")
    assert np.allclose(np.diff(recording.t), 0.01)
    # Length: half a second before the press, the hold, 0.4 s after the release.
    first, stop = recording.press_window()
    held_s = performance.released_at - performance.pressed_at
    assert abs((stop - first) / 100.0 - held_s) < 0.06, ((stop - first) / 100.0, held_s)
    assert 0.42 <= recording.t[first] <= 0.55
    assert 0.38 <= recording.t[-1] - recording.t[stop - 1] <= 0.45
    kept = recording.metadata["phone"]
    assert 50 <= kept["median_rate_hz"] <= 100 and kept["largest_gap_s"] < 0.25  # a loaded machine delays some events
    assert len(kept["original_t_s"]) == kept["samples"]
    # Accelerations: at rest gravity on z, to the browser's precision (Chromium
    # rounds motion readings to 0.1 m/s^2 against fingerprinting); over the hold
    # the scripted curve, once the emulation's delay (the sensor's 60 Hz and the
    # protocol's round trips) is taken out.
    assert np.allclose(recording.accel[:first], [0.0, 0.0, 1.0], atol=PRECISION_G)
    readings = np.array(performance.readings)
    wall = readings[:, 0] - performance.pressed_at + recording.t[first]
    scripted_g = readings[:, 1:] / GRAVITY
    errors = []
    for lag in np.arange(-0.08, 0.0801, 0.004):
        expected = np.column_stack([np.interp(recording.t, wall + lag, scripted_g[:, a]) for a in range(3)])
        errors.append(np.sqrt(np.mean((recording.accel - expected) ** 2)))
    peak = np.abs(scripted_g[:, 0]).max()
    # What this run measured, for docs/phone.md (written before the checks on it).
    path = capture_io.save_recording(recording, tmp_path / "swipe.csv")
    measured = measure_json(path)
    (artifacts / "phone-measured.json").write_text(json.dumps({
        "scripted_displacement_m": SWIPE.displacement_m, "measured_displacement_m": measured["displacement_m"],
        "held_s_scripted": round(held_s, 3), "held_s_recorded": (stop - first) / 100.0,
        "samples": recording.n_samples, "rate_hz": recording.rate,
        "phone_events": kept["samples"], "phone_median_rate_hz": kept["median_rate_hz"],
        "phone_largest_gap_s": kept["largest_gap_s"], "scripted_peak_g": round(float(peak), 4),
        "rms_error_g_best_lag": round(float(min(errors)), 4),
        "best_lag_s": round(float(np.arange(-0.08, 0.0801, 0.004)[int(np.argmin(errors))]), 3),
    }, indent=1))
    assert min(errors) < 0.1 * peak, (min(errors), peak)
    assert abs(np.abs(recording.accel[:, 0]).max() - peak) < 0.1 * peak
    # The size, by the workbench's own measurement.
    assert abs(measured["displacement_m"] - SWIPE.displacement_m) <= 0.1 * SWIPE.displacement_m, measured
    assert capture_io.load_recording(path).metadata["phone"] == kept


def test_three_gestures_twice_are_recognised(phone, phone_server):
    from workbench.recognition.recognizer import GestureRecognizer

    takes = {}
    for motion in (SWIPE, LIFT, PUSH):
        takes[motion.name] = [record(phone, phone_server, motion, motion.name)[0] for _ in range(2)]
    recognizer = GestureRecognizer.from_recipe("default").fit(
        {name: [first] for name, (first, _second) in takes.items()})
    answers = {name: recognizer.predict(second).label for name, (_first, second) in takes.items()}
    assert answers == {name: name for name in takes}, answers


def test_the_page_says_what_the_workbench_does(phone, phone_server):
    assert "Press Record on the workbench" in phone.status()
    source = PhoneSource(phone_server, label="x")
    source.start()
    phone.page.wait_for_function("() => window.__workbenchRemote.state().listening", timeout=5000)
    assert "listening" in phone.status()
    with pytest.raises(ValueError, match="never held"):
        source.stop()
    phone.page.wait_for_function("() => !window.__workbenchRemote.state().listening", timeout=5000)


def test_the_page_in_a_wrong_token_or_without_one_is_refused(browser, phone_server):
    context = browser.new_context(ignore_https_errors=True)
    try:
        page = context.new_page()
        base = f"https://127.0.0.1:{phone_server.port}"
        for url in (base + "/", base + "/" + "A" * 32, phone_server.url + "x", base + "/etc/passwd"):
            assert page.goto(url).status == 403, url
        assert "Hold to record" not in page.content()
        refused = page.evaluate("""url => new Promise(done => {
            const socket = new WebSocket(url);
            socket.onopen = () => done('open');
            socket.onerror = () => done('refused');
        })""", f"wss://127.0.0.1:{phone_server.port}/{'B' * 32}/ws")
        assert refused == "refused"
    finally:
        context.close()


def test_the_record_command_writes_what_the_phone_did(browser, tmp_path):
    """``workbench record --source phone 127.0.0.1``: the address it prints is the page."""
    output = tmp_path / "lift.csv"
    env = {**os.environ, "PYTHONPATH": str(PROJECT_ROOT), "XDG_DATA_HOME": str(tmp_path / "data")}
    process = subprocess.Popen(
        [sys.executable, "-m", "workbench", "record", "--source", "phone", "127.0.0.1", "--label", "lift",
         "-o", str(output), "--timeout", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=PROJECT_ROOT, env=env)
    try:
        url = None
        deadline = time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            line = process.stderr.readline()
            if not line:
                break
            found = re.search(r"https://127\.0\.0\.1:\d+/[A-Za-z0-9_-]+", line)
            url = found.group(0) if found else None
        assert url, "the command printed no address"
        with scripted_phone(browser, url) as scripted:
            scripted.start_sensing()
            scripted.perform(LIFT)
            stdout, stderr = process.communicate(timeout=60)
        assert process.returncode == 0, stderr
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert "wrote" in stdout and "Released: done." in stderr
    recording = capture_io.load_recording(output)
    assert recording.label == "lift" and recording.source == "phone"
    assert oct((tmp_path / "data" / "cartoon-motion-workbench" / "phone" / "phone-key.pem")
               .stat().st_mode & 0o777) == "0o600"
    measured = measure_json(output)
    assert abs(measured["displacement_m"] - LIFT.displacement_m) <= 0.1 * LIFT.displacement_m, measured
