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
