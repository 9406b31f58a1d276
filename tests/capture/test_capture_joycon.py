"""The Joy-Con driver against the fake Joy-Con: subcommands, IMU reports, B-delimited orders."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.capture import joycon
from workbench.capture.fakeremote import FakeHidBackend, FakeJoyCon, FakeRemote, Faults
from workbench.capture.recording import (
    BUTTON_A, BUTTON_B, BUTTON_HOME, BUTTON_LEFT, BUTTON_MINUS, BUTTON_ONE, BUTTON_PLUS,
    BUTTON_TWO, BUTTON_UP,
)
from workbench.capture.sources import JoyConSource
from workbench.capture.wiimote import ButtonRecorder, RemoteDisconnected, WiimoteError
from workbench.cli import main

N = 600


def known_stream(press=200, release=400):
    accel = np.tile([0, 0, 4096], (N, 1))
    accel[press:release, 0] = np.linspace(-8000, 8000, release - press).astype(int)
    buttons = np.zeros(N, dtype=np.int64)
    buttons[press:release] = BUTTON_B
    return accel, buttons


def open_fake(faults=None, **options):
    accel, buttons = known_stream()
    device = FakeJoyCon(accel, buttons, faults=faults, **options)
    return device, joycon.JoyCon.open(backend=FakeHidBackend([device]), clock=device.now)


def test_report_layouts():
    samples = [(1, -2, 4096), (-32768, 32767, 0), (100, 200, 300)]
    report = joycon.encode_full_report(7, joycon.encode_buttons(BUTTON_B), samples)
    assert len(report) == 49 and report[0] == 0x30 and report[1] == 7
    assert report[13:15] == (1).to_bytes(2, "little", signed=True)
    assert joycon.decode_imu(report) == samples
    assert joycon.decode_buttons(report) == BUTTON_B
    for mask in (BUTTON_A, BUTTON_ONE | BUTTON_TWO, BUTTON_PLUS | BUTTON_MINUS | BUTTON_HOME,
                 BUTTON_UP | BUTTON_LEFT, BUTTON_B | BUTTON_A):
        for product in joycon.PRODUCTS:
            padded = b"\0\0\0" + joycon.encode_buttons(mask, product)
            assert joycon.decode_buttons(padded) == mask
    assert joycon.encode_buttons(BUTTON_B, 0x2006) == bytes([0, 0, 0x80])   # ZL on the left


def test_enumerate_and_initialise():
    left = FakeJoyCon(np.zeros((3, 3)), product_id=0x2006, path=b"/dev/hidraw6")
    right = FakeJoyCon(np.zeros((3, 3)), path=b"/dev/hidraw7")
    backend = FakeHidBackend([left, right, FakeRemote()])
    assert [(c.path, c.product_string) for c in joycon.find_joycons(backend)] == [
        (b"/dev/hidraw6", "Joy-Con (L)"), (b"/dev/hidraw7", "Joy-Con (R)")]
    controller = joycon.JoyCon.open(b"/dev/hidraw7", backend=backend, clock=right.now)
    assert controller.name == "Joy-Con (R)" and right.opened == 1 and left.opened == 0
    assert right.subcommands == [(0x40, b"\x01"), (0x03, b"\x30"), (0x30, b"\x01")]
    first = right.written[0]
    assert len(first) == 49 and first[:12] == bytes.fromhex("01 00 00 01 40 40 00 01 40 40 40 01")
    assert [w[1] for w in right.written] == [0, 1, 2]      # the packet counter
    assert right.imu and right.mode == 0x30 and right.lights == 1
    assert controller.calibration.origin == "nominal-8g"


def test_known_acceleration_at_200_hz_delimited_by_b():
    accel, buttons = known_stream()
    device, controller = open_fake()
    seen = []
    recording = ButtonRecorder(controller, on_sample=seen.append, pre_roll_s=0.2,
                               post_roll_s=0.2, rate=joycon.NOMINAL_RATE,
                               source="joycon").record(timeout=10)
    assert recording.rate == 200.0
    np.testing.assert_allclose(np.diff(recording.t), 0.005, atol=1e-9)
    first, stop = recording.press_window()
    assert first == 40
    # Buttons come once per report of three samples: the report holding samples
    # 198-200 carries the press, so the order shows from sample 198; the report
    # 399-401 carries the release.
    begin = 198 - first
    np.testing.assert_array_equal(recording.accel, accel[begin:begin + recording.n_samples] / 4096)
    assert begin + stop == 399
    assert seen[0].raw == (0, 0, 4096)
    assert device.lights == 1          # player 1 again after the order


def test_left_joycon_order_held_with_zl():
    accel, buttons = known_stream()
    device = FakeJoyCon(accel, buttons, product_id=0x2006)
    controller = joycon.JoyCon.open(backend=FakeHidBackend([device]), clock=device.now)
    recording = ButtonRecorder(controller, pre_roll_s=0.1, rate=200).record(timeout=10)
    assert 199 <= recording.pressed().sum() <= 201


def test_faults():
    device, controller = open_fake(Faults(write_failures=2))
    assert device.writes_refused == 2 and controller.stats["write_retries"] == 2
    with pytest.raises(WiimoteError, match="refused report 0x01"):
        open_fake(Faults(writes_always_fail=True))
    device, controller = open_fake(Faults(disconnect_at=300))
    with pytest.raises(RemoteDisconnected) as caught:
        ButtonRecorder(controller, pre_roll_s=0.1, rate=200).record(timeout=10)
    assert caught.value.recording.pressed()[-1]
    locked = FakeJoyCon(np.zeros((3, 3)), faults=Faults(permission_denied=True))
    with pytest.raises(PermissionError, match=r'70-joycon.rules'):
        joycon.JoyCon.open(backend=FakeHidBackend([locked]))
    with pytest.raises(WiimoteError, match="no Joy-Con found"):
        joycon.JoyCon.open(backend=FakeHidBackend([FakeRemote()]))


def test_joycon_source_and_cli(tmp_path, monkeypatch, capsys):
    accel, buttons = known_stream()
    device = FakeJoyCon(accel, buttons)
    recording = JoyConSource(backend=FakeHidBackend([device]), clock=device.now,
                             label="push").record(timeout=10)
    assert recording.source == "joycon" and recording.label == "push"
    assert recording.press_window()[0] == 100   # 0.5 s of rest at 200 Hz
    import workbench.capture.sources as sources

    real = sources.JoyConSource
    fresh = FakeJoyCon(accel, buttons)
    monkeypatch.setattr(sources, "JoyConSource", lambda path, label: real(
        path, label=label, backend=FakeHidBackend([fresh]), clock=fresh.now))
    out = tmp_path / "j.csv"
    assert main(["record", "--source", "joycon", "--label", "push", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert "Joy-Con (R) ready" in captured.err and "calibration nominal-8g" in captured.out
    assert main(["measure", str(out)]) == 0
