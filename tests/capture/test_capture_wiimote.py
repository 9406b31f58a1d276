"""The driver against the fake remote: every step of the protocol and every fault."""

from __future__ import annotations

import time

import numpy as np
import pytest

from workbench.capture import protocol as p
from workbench.capture import wiimote as wiimote_module
from workbench.capture.fakeremote import FakeHidBackend, FakeRemote, Faults, wii_u_pro_entry
from workbench.capture.recording import BUTTON_A, BUTTON_B
from workbench.capture.wiimote import (
    ButtonRecorder, RemoteDisconnected, Wiimote, WiimoteError, find_remotes, hid_backend,
)

CALIBRATION = p.decode_calibration(p.REAL_CALIBRATION_BLOCK)
PRESS, RELEASE, N = 40, 120, 170


def known_stream(n=N, press=PRESS, release=RELEASE):
    """A known acceleration (g): a 2 Hz wave on x and y on top of gravity on z."""
    t = np.arange(n) / 100.0
    g = np.column_stack([0.8 * np.sin(2 * np.pi * 2 * t), 0.5 * np.cos(2 * np.pi * 2 * t),
                         np.ones(n)])
    g[:press] = g[release:] = [0.0, 0.0, 1.0]
    buttons = np.zeros(n, dtype=np.int64)
    buttons[press:release] = BUTTON_B
    return g, CALIBRATION.g_to_counts(g), buttons


def open_fake(faults=None, n=N, **remote_options):
    g, raw, buttons = known_stream(n)
    remote = FakeRemote(raw, buttons, faults=faults, **remote_options)
    backend = FakeHidBackend([remote])
    return remote, Wiimote.open(backend=backend, clock=remote.now)


def record(wiimote, **options):
    options.setdefault("pre_roll_s", PRESS / 100)
    options.setdefault("post_roll_s", (N - RELEASE) / 100)
    return ButtonRecorder(wiimote, label="wave", **options).record(timeout=10)


def test_enumerate_finds_remotes_not_the_wii_u_pro_controller():
    plain = FakeRemote(path=b"/dev/hidraw1")
    motion_plus = FakeRemote(path=b"/dev/hidraw2", product_id=0x0330,
                             product_string="Nintendo RVL-CNT-01-TR")
    keyboard = {"path": b"/dev/hidraw3", "vendor_id": 0x046D, "product_id": 0xC31C,
                "product_string": "USB Keyboard", "serial_number": ""}
    backend = FakeHidBackend([plain, motion_plus], [wii_u_pro_entry(), keyboard])
    found = find_remotes(backend)
    assert [(r.path, r.product_id) for r in found] == [(b"/dev/hidraw1", 0x0306),
                                                       (b"/dev/hidraw2", 0x0330)]
    remote = Wiimote.open(b"/dev/hidraw2", backend=backend, clock=motion_plus.now)
    assert remote.name == "Nintendo RVL-CNT-01-TR" and motion_plus.opened == 1
    assert plain.opened == 0


def test_backend_is_hidraw_on_linux_hid_elsewhere():
    assert hid_backend("linux").__name__ == "hidraw"
    assert hid_backend("darwin").__name__ == "hid"
    assert hid_backend("win32").__name__ == "hid"



def test_find_remotes_asks_the_system_backend_when_given_none(monkeypatch):
    # Without a backend, find_remotes enumerates through hid_backend(): the Wii Remotes
    # it lists are exactly the system's, the Wii U Pro controller and others left out.
    remote = FakeRemote(path=b"/dev/hidraw9")
    system = FakeHidBackend([remote], [wii_u_pro_entry()])
    monkeypatch.setattr(wiimote_module, "hid_backend", lambda platform=None: system)
    assert [(r.path, r.product_id) for r in find_remotes()] == [(b"/dev/hidraw9", 0x0306)]


def test_open_reads_calibration_lights_led_and_selects_0x31():
    remote, wiimote = open_fake()
    assert remote.written == [bytes.fromhex("17 00 00 00 16 00 0a"), bytes.fromhex("11 10"),
                              bytes.fromhex("12 04 31")]
    assert wiimote.calibration.zero == (531, 520, 536)
    assert wiimote.calibration.one_g == (636, 628, 638)
    assert wiimote.calibration.origin == "eeprom-0x16" and wiimote.calibration_problems == []
    assert remote.mode == p.IN_BUTTONS_ACCEL and remote.continuous and remote.leds == p.LED_1
    assert not remote.rumble and all(len(w) < 2 or w[1] & 1 == 0 for w in remote.written)


def test_corrupt_calibration_falls_back_to_the_copy_then_to_defaults():
    corrupt = bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 00")
    remote, wiimote = open_fake(calibration_block=corrupt, backup_block=p.REAL_CALIBRATION_BLOCK)
    assert wiimote.calibration.origin == "eeprom-0x20"
    assert wiimote.calibration.zero == (531, 520, 536)
    assert "checksum" in wiimote.calibration_problems[0]
    assert bytes.fromhex("17 00 00 00 20 00 0a") in remote.written
    remote, wiimote = open_fake(calibration_block=corrupt, backup_block=bytes(10))
    assert wiimote.calibration == p.DEFAULT_CALIBRATION
    assert [text.split(":")[0] for text in wiimote.calibration_problems] == [
        "eeprom-0x16", "eeprom-0x20"]
    remote, wiimote = open_fake(Faults(calibration_read_error=True))
    assert wiimote.calibration.origin == "defaults"
    assert "error 8" in wiimote.calibration_problems[0]
    recording = record(wiimote)
    assert recording.calibration["origin"] == "defaults"
    assert "calibration_problems" in recording.metadata


def test_unasked_reports_during_the_calibration_read_are_ignored():
    remote, wiimote = open_fake(Faults(foreign_reply_during_calibration=True))
    assert wiimote.calibration.origin == "eeprom-0x16"
    assert wiimote.stats["foreign_replies"] == 1 and wiimote.stats["status_reports"] == 1


def test_100hz_stream_of_a_known_acceleration_delimited_by_b():
    g, raw, buttons = known_stream()
    remote, wiimote = open_fake()
    seen = []
    recorder = ButtonRecorder(wiimote, label="wave", on_sample=seen.append, pre_roll_s=0.2,
                              post_roll_s=0.1)
    recording = recorder.record(timeout=10)
    # 20 rest samples before the press, the order, 10 after the release.
    assert recording.n_samples == 20 + (RELEASE - PRESS) + 10
    assert recording.press_window() == (20, 20 + RELEASE - PRESS)
    np.testing.assert_allclose(np.diff(recording.t), 0.01, atol=1e-9)
    expected = CALIBRATION.counts_to_g(raw[PRESS - 20:RELEASE + 10])
    np.testing.assert_array_equal(recording.accel, expected)
    np.testing.assert_allclose(recording.accel, g[PRESS - 20:RELEASE + 10], atol=0.019)  # y, z: 2 counts
    assert recording.rate == 100.0 and recording.label == "wave"
    assert recording.source == "wiimote" and recording.device == "Nintendo RVL-CNT-01"
    assert recording.metadata["complete"] is True
    # Live stream: every sample went to the callback and the queue, the first ones
    # before the press too.
    assert len(seen) == recorder.samples.qsize() == PRESS + (RELEASE - PRESS) + 10
    assert seen[0].raw == tuple(raw[0])
    assert seen[-1].t - seen[PRESS - 20].t == pytest.approx(recording.t[-1])
    # LED 1 while armed, all four while B is held, back to LED 1.
    assert remote.led_history == [0x10, 0x10, 0xF0, 0x10, 0x10]


def test_unsolicited_status_reports_re_send_the_mode():
    clean = record(open_fake()[1])
    remote, wiimote = open_fake(Faults(status_at=(10, 60, 100)))
    recording = record(wiimote)
    assert wiimote.stats["status_reports"] == 3
    assert remote.written.count(bytes.fromhex("12 04 31")) == 4
    np.testing.assert_array_equal(recording.accel, clean.accel)   # nothing lost


def test_read_replies_nobody_asked_for_are_ignored():
    clean = record(open_fake()[1])
    remote, wiimote = open_fake(Faults(foreign_replies_at=(5, 50, 51, 90)))
    recording = record(wiimote)
    assert wiimote.stats["foreign_replies"] == 4
    np.testing.assert_array_equal(recording.accel, clean.accel)


def test_write_returning_minus_one_is_retried_then_reported():
    remote, wiimote = open_fake(Faults(write_failures=3))
    assert remote.writes_refused == 3 and wiimote.stats["write_retries"] == 3
    assert wiimote.calibration.origin == "eeprom-0x16"
    assert record(wiimote).n_samples == N
    with pytest.raises(WiimoteError, match=r"refused report 0x17 5 times \(write returned -1"):
        open_fake(Faults(writes_always_fail=True))


def test_disconnect_mid_recording_keeps_the_samples():
    remote, wiimote = open_fake(Faults(disconnect_at=90))
    with pytest.raises(RemoteDisconnected, match="disconnected") as caught:
        record(wiimote)
    partial = caught.value.recording
    assert partial is not None and partial.n_samples == 90
    assert partial.pressed()[-1] and partial.press_window() == (PRESS, 90)
    assert partial.metadata["complete"] is False and "disconnected" in partial.metadata["error"]
    # Before anything was kept, there is nothing to keep.
    remote, wiimote = open_fake(Faults(disconnect_at=0))
    with pytest.raises(RemoteDisconnected) as caught:
        ButtonRecorder(wiimote).record(timeout=10)
    assert caught.value.recording is None


def test_permission_error_says_how_to_fix_it():
    remote = FakeRemote(path=b"/dev/hidraw5", faults=Faults(permission_denied=True))
    with pytest.raises(PermissionError) as caught:
        Wiimote.open(backend=FakeHidBackend([remote]))
    message = str(caught.value)
    assert "/dev/hidraw5" in message and "udev" in message
    assert 'KERNELS=="*057E:0306*"' in message and "udevadm" in message


def test_other_open_failures_and_no_remote():
    with pytest.raises(WiimoteError, match="no Wii Remote found.*simulated"):
        Wiimote.open(backend=FakeHidBackend([]))
    with pytest.raises(WiimoteError, match="cannot open the Wii Remote at /dev/hidraw8"):
        Wiimote.open(b"/dev/hidraw8", backend=FakeHidBackend([FakeRemote()]))


def test_kernel_hid_wiimote_driver_traffic():
    """hid-wiimote answers each 0x20 by setting buttons-only mode after ours, and probes
    for a MotionPlus every 4 s: the driver gets its 0x31 stream back each time."""
    n = 900   # the order ends at 7 s: one MotionPlus probe (at 4 s) on the way
    g = np.tile([0.0, 0.0, 1.0], (n, 1))
    g[300:600, 0] = 0.5
    buttons = np.zeros(n, dtype=np.int64)
    buttons[300:600] = BUTTON_B
    remote = FakeRemote(CALIBRATION.g_to_counts(g), buttons,
                        faults=Faults(kernel_driver=True, status_at=(100, 400, 500)))
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    recording = ButtonRecorder(wiimote, pre_roll_s=1.0, post_roll_s=1.0).record(timeout=10)
    assert (p.IN_BUTTONS, False) in remote.mode_history     # the kernel did take over
    assert remote.mode == p.IN_BUTTONS_ACCEL and remote.continuous  # and we took it back
    assert wiimote.stats["foreign_replies"] == 1 and wiimote.stats["acks"] >= 2
    first, stop = recording.press_window()
    held = stop - first
    assert 280 <= held <= 300            # a few samples lost while the kernel's mode held
    assert np.allclose(recording.accel[first:stop, 0], 0.5, atol=0.01)
    assert recording.metadata["complete"] is True
    assert np.all(np.diff(recording.t) > 0)


def test_record_stops_its_thread_when_the_time_runs_out():
    remote = FakeRemote()     # at rest, nobody presses B; as fast as the CPU allows
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    recorder = ButtonRecorder(wiimote)
    with pytest.raises(TimeoutError, match="no complete order within 0.2 s"):
        recorder.record(timeout=0.2)
    assert not recorder._thread.is_alive()
    queued = recorder.samples.qsize()
    time.sleep(0.05)
    assert recorder.samples.qsize() == queued


def test_stop_early_and_waiting_for_b():
    remote = FakeRemote()     # lying at rest, nobody pressing anything
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    recorder = ButtonRecorder(wiimote, max_wait_s=0.2)
    with pytest.raises(TimeoutError, match="B was not pressed within 0.2 s"):
        recorder.start().wait(10)
    # A remote at rest with nobody pressing B: stop() says nothing was recorded.
    remote = FakeRemote(realtime=True)
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    recorder = ButtonRecorder(wiimote).start()
    deadline = time.monotonic() + 5
    while recorder.samples.qsize() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    with pytest.raises(ValueError, match="B was never pressed"):
        recorder.stop()
    assert recorder.samples.qsize() > 0
    # Another button delimits the order when asked.
    g, raw, buttons = known_stream()
    remote = FakeRemote(raw, np.where(buttons, BUTTON_A, 0))
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    recording = ButtonRecorder(wiimote, button=BUTTON_A, pre_roll_s=0.1).record(timeout=10)
    assert recording.press_window(BUTTON_A) == (10, 10 + RELEASE - PRESS)


def test_stop_while_b_is_held_returns_the_partial_order():
    g, raw, buttons = known_stream(n=300, press=20, release=300)
    remote = FakeRemote(raw, buttons, realtime=True)
    wiimote = Wiimote.open(backend=FakeHidBackend([remote]), clock=remote.now)
    recorder = ButtonRecorder(wiimote, pre_roll_s=0.1).start()
    deadline = time.monotonic() + 5
    while recorder.state != "recording" and time.monotonic() < deadline:
        time.sleep(0.01)
    recording = recorder.stop()
    assert recording.pressed()[-1] and recording.metadata["complete"] is False
    # Wall-clock times: increasing, about 100 per second (loosely: the machine is shared).
    assert np.all(np.diff(recording.t) > 0)
    assert recording.t[-1] >= 0.005 * (recording.n_samples - 1)


def test_callback_errors_are_not_swallowed():
    remote, wiimote = open_fake()

    def broken(sample):
        raise RuntimeError("plot failed")

    with pytest.raises(RuntimeError, match="plot failed"):
        ButtonRecorder(wiimote, on_sample=broken).record(timeout=10)
