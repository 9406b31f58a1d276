"""``workbench record`` and ``workbench measure`` through workbench.cli.main."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.capture import sources
from workbench.capture.fakeremote import FakeHidBackend, FakeRemote, Faults
from workbench.capture.io import load_recording, save_recording
from workbench.capture.simulated import simulate_gesture, simulate_stream
from workbench.cli import main


def test_record_simulated_then_measure(tmp_path, capsys):
    out = tmp_path / "c.csv"
    assert main(["record", "--source", "simulated", "circle", "--label", "circle",
                 "-o", str(out)]) == 0
    assert "calibration eeprom-0x16" in capsys.readouterr().out
    recording = load_recording(out)
    assert recording.label == "circle" and recording.source == "simulated"
    np.testing.assert_allclose(recording.accel, simulate_gesture("circle").accel, atol=1e-4)
    assert main(["measure", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["label"] == "circle" and data["file"] == str(out)
    # A circle of 20 cm radius: its size is the diameter, 0.4 m (within the simulated
    # hand's variation), and B = 1 + 4 (1 - 2^(-d / 0.6 m)), about 2.5 for it.
    assert data["displacement_m"] == pytest.approx(0.4, rel=0.15)
    assert data["magnitude"] == pytest.approx(
        1 + 4 * (1 - 2 ** (-data["displacement_m"] / 0.6)), rel=1e-12)
    assert data["magnitude"] == pytest.approx(2.48, abs=0.2)
    assert data["duration_s"] == pytest.approx(data["n_samples"] / 100.0)
    assert 1.0 < data["duration_s"] < 2.0
    assert main(["measure", str(out)]) == 0
    text = capsys.readouterr().out
    assert "magnitude" in text and "displacement" in text and " m " in text and "duration" in text


def test_record_simulated_options(tmp_path):
    out = tmp_path / "p.csv"
    assert main(["record", "--source", "simulated", "push", "--seed", "4", "--speed", "1.5",
                 "--size", "0.7", "--tilt", "20", "-o", str(out)]) == 0
    recording = load_recording(out)
    assert recording.label == "push"
    assert recording.metadata["seed"] == 4 and recording.metadata["tilt_deg"] == 20


def test_record_replay(tmp_path):
    original = save_recording(simulate_gesture("shake", seed=2), tmp_path / "in.csv")
    out = tmp_path / "out.csv"
    assert main(["record", "--source", "replay", str(original), "--label", "wobble",
                 "-o", str(out)]) == 0
    replayed = load_recording(out)
    assert replayed.label == "wobble" and replayed.source == "replay"
    np.testing.assert_allclose(replayed.accel, load_recording(original).accel)


@pytest.mark.parametrize("argv, words", [
    (["--source", "kinect"], "must be one of wiimote, joycon, phone, replay, simulated"),
    (["--source", "phone", "localhost"], "is not ADDRESS[:PORT]"),
    (["--source", "phone", "127.0.0.1:99999"], "port 99999"),
    (["--source", "phone", "a", "b"], "at most one"),
    (["--source", "simulated"], "needs one GESTURE"),
    (["--source", "replay"], "needs one FILE"),
    (["--source", "simulated", "wave"], "unknown gesture 'wave'"),
    (["--source", "replay", "/nonexistent/x.csv"], "x.csv"),
    (["--source", "wiimote", "a", "b"], "at most one"),
])
def test_record_errors_are_one_line(tmp_path, capsys, argv, words):
    assert main(["record", *argv, "-o", str(tmp_path / "x.csv")]) == 1
    error = capsys.readouterr().err
    assert words in error and error.startswith("workbench record: error:")
    assert error.count("\n") == 1 and not (tmp_path / "x.csv").exists()


def test_record_wiimote_without_a_remote(tmp_path, capsys, monkeypatch):
    real = sources.WiimoteSource
    monkeypatch.setattr(sources, "WiimoteSource", lambda path, label: real(
        path, label=label, backend=FakeHidBackend([])))
    assert main(["record", "--source", "wiimote", "-o", str(tmp_path / "x.csv")]) == 1
    assert "no Wii Remote found" in capsys.readouterr().err


def test_record_wiimote_disconnect_saves_what_was_recorded(tmp_path, capsys, monkeypatch):
    stream = simulate_stream("swipe_left")
    press = int(np.flatnonzero(stream.buttons)[0])
    remote = FakeRemote(stream.raw, stream.buttons, faults=Faults(disconnect_at=press + 30))
    real = sources.WiimoteSource
    monkeypatch.setattr(sources, "WiimoteSource", lambda path, label: real(
        path, label=label, backend=FakeHidBackend([remote]), clock=remote.now))
    out = tmp_path / "partial.csv"
    assert main(["record", "--source", "wiimote", "--label", "swipe_left", "-o", str(out)]) == 1
    error = capsys.readouterr().err
    assert "ready: hold B" in error and "B down: recording..." in error
    assert "disconnected" in error and "saved to" in error and str(out) in error
    partial = load_recording(out)
    assert partial.label == "swipe_left" and partial.pressed()[-1]
    assert partial.n_samples == press + 30


def test_measure_errors(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,ax,ay\n0,0,0\n", encoding="utf-8")
    assert main(["measure", str(bad)]) == 1
    assert "bad.csv, line 1: missing column(s) az" in capsys.readouterr().err
    assert main(["measure", str(tmp_path / "missing.csv")]) == 1
    assert "missing.csv" in capsys.readouterr().err
