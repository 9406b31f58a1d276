"""The Record step's phone source without a browser: the server listens only
while the phone source is chosen and the step is on screen (checked in the
kernel's own socket table, /proc/net/tcp, and by connecting); its address is
shown as a QR code and as text; a phone (a WebSocket client here) moves the
live plot while it streams and its order is saved as a recording."""

from __future__ import annotations

import json
import socket
import sys
import threading
import time

import numpy as np
import pytest

from workbench.capture import io as capture_io
from workbench.ui.app import Workbench
from workbench.ui.phone import qr_png

from tests.capture.test_capture_phone import samples_message, talk
from tests.listening import listening_ports


def answers(port: int) -> bool:
    with socket.socket() as probe:
        probe.settimeout(1)
        return probe.connect_ex(("127.0.0.1", port)) == 0


needs_proc = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="listing a run's processes needs Linux")


@pytest.fixture
def bench(tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_PHONE_ADDRESS", "127.0.0.1")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    workbench = Workbench(recordings_dir=tmp_path / "recordings")
    yield workbench
    workbench.panel("record").phone.hide()


@needs_proc
def test_the_server_listens_only_while_the_phone_source_is_in_use(bench):
    record = bench.panel("record")
    assert listening_ports() == set()              # nothing before the phone source
    record.source.value = "phone"
    port = record.phone.server.port
    assert listening_ports() == {port} and answers(port)
    url = record.phone.url
    assert url.startswith(f"https://127.0.0.1:{port}/") and url in record.phone.address.value
    assert record.phone.qr.value == qr_png(url) and bytes(record.phone.qr.value).startswith(b"\x89PNG")
    assert record.phone.box in record.source_options.children
    assert record.record_button.description == "Record (phone)"
    record.source.value = "simulated"              # another source: the server stops
    assert listening_ports() == set() and not answers(port)
    assert bytes(record.phone.qr.value) == b""
    record.source.value = "phone"
    again = record.phone.server.port
    assert record.phone.url != url                 # a fresh token each time
    record.load_bundled()                          # unlocks the next step
    assert bench.go(1)                             # the step leaves the screen
    assert listening_ports() == set() and not answers(again)
    assert bench.go(0)
    assert listening_ports() == {record.phone.server.port}
    record.phone.hide()
    assert listening_ports() == set()


def test_the_phone_moves_the_live_plot_and_its_order_is_saved(bench, tmp_path):
    record = bench.panel("record")
    record.source.value = "phone"
    record.label.value = "swipe"
    server = record.phone.server
    record.record_button.value = True
    seen = []

    def watch():
        while record.record_button.value:
            seen.append(len(record.live_lines.x))
            time.sleep(0.02)

    watcher = threading.Thread(target=watch)
    watcher.start()
    rows = []
    for i in range(200):   # 2 s at 100 Hz: still, 1 s held with a push along x, still
        held = 60 <= i < 140
        ax = 3.0 * np.sin(np.pi * (i - 60) / 40) if held else 0.0
        rows.append([1000.0 + 10 * i, ax, 0.0, 9.80665, int(held)])
    messages = [samples_message(rows[i:i + 10]) for i in range(0, 200, 10)]
    talk(server, messages, wait_s=1.5)
    record.capture_thread.join(timeout=20)
    watcher.join()
    assert record.last_error is None
    assert any(0 < n < 150 for n in seen), seen   # the plot grew while the samples came
    recording = bench.state.recordings[-1]
    assert recording.label == "swipe" and recording.source == "phone" and recording.rate == 100.0
    first, stop = recording.press_window()
    assert abs((stop - first) - 80) <= 1
    assert abs(recording.accel[:, 0].max() - 3.0 / 9.80665) < 1e-3
    saved = capture_io.load_recording(record.last_path)
    assert saved.metadata["phone"]["samples"] == len(saved.metadata["phone"]["original_t_s"])
    assert json.loads(json.dumps(saved.metadata))["phone"]["holding"].startswith("flat in the palm")
