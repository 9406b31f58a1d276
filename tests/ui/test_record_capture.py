"""The record panel's capture: stopped early, ended by B, or cut by a disconnect,
a recording is saved exactly once (and what a disconnect leaves is saved too)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from workbench.ui.app import Workbench


def _wait_for(condition, timeout=20.0):
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise AssertionError("timed out")
        time.sleep(0.01)


def test_stop_clicked_while_recording_saves_once(tmp_path):
    folder = tmp_path / "recordings"
    bench = Workbench(recordings_dir=folder, realtime=True)  # the remote streams at 100 Hz
    record = bench.panel("record")
    record.source.value = "simulated"
    record.gesture.value = "circle"
    record.record_button.value = True
    source = record._capture
    _wait_for(lambda: source._recorder.state == "recording")  # B held on the remote
    time.sleep(0.2)
    record.record_button.value = False            # clicked again: stop early
    record.capture_thread.join(timeout=20)
    assert not record.capture_thread.is_alive()
    assert record.last_error is None
    assert len(bench.state.recordings) == 1
    assert len(bench.state.vocabulary["circle"]) == 1
    assert len(list(folder.glob("*.csv"))) == 1


def test_a_disconnect_mid_recording_saves_the_samples_so_far(tmp_path, monkeypatch):
    from workbench.capture.fakeremote import Faults
    from workbench.capture.io import load_recording
    from workbench.capture.simulated import simulate_stream
    from workbench.capture.sources import SimulatedSource

    held = np.flatnonzero(simulate_stream("circle", seed=0).buttons)
    cut = int(held[0]) + 40  # 40 samples into the gesture, B still held
    assert cut < held[-1]
    folder = tmp_path / "recordings"
    bench = Workbench(recordings_dir=folder, realtime=False)
    record = bench.panel("record")
    record.source.value = "simulated"
    record.gesture.value = "circle"
    monkeypatch.setattr(record, "_make_source", lambda: SimulatedSource(
        "circle", seed=0, realtime=False, faults=Faults(disconnect_at=cut)))
    record.record_button.value = True
    record.capture_thread.join(timeout=20)
    assert record.record_button.value is False
    assert "disconnected" in record.status.value and "partial" in record.status.value
    saved = list(folder.glob("*.csv"))
    assert len(saved) == 1 and len(bench.state.recordings) == 1
    recording = bench.state.recordings[0]
    assert recording.label == "circle"
    assert recording.metadata["partial"] is True and recording.metadata["complete"] is False
    assert "disconnected" in recording.metadata["error"]
    assert 40 <= recording.n_samples <= cut + 1 and recording.pressed().any()
    again = load_recording(saved[0])  # the file says so too
    assert again.metadata["partial"] is True and again.n_samples == recording.n_samples


def test_the_record_button_speaks_of_b_only_for_a_wii_remote_and_the_label_is_announced(tmp_path):
    from workbench.ui.app import Workbench

    panel = Workbench(recordings_dir=tmp_path / "recordings", realtime=False).panel("record")
    panel.source.value = "simulated"
    assert "B" not in panel.record_button.description.replace("Record", "")
    panel.label.value = "circle"
    panel.source.value = "replay"
    assert panel.record_button.description == "Replay the file"
    assert "circle" in panel.status.value and "change the label" in panel.status.value
