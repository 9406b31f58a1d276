"""Report layouts of the Wii Remote, checked against the public examples in the notes."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.capture import protocol
from workbench.capture.recording import BUTTON_A, BUTTON_B, BUTTON_HOME, BUTTON_LEFT, BUTTON_PLUS


def test_real_eeprom_dump_decodes_to_the_published_values():
    block = bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e")
    assert block == protocol.REAL_CALIBRATION_BLOCK
    calibration = protocol.decode_calibration(block)
    assert calibration.zero == (531, 520, 536)
    assert calibration.one_g == (636, 628, 638)
    assert protocol.checksum(block) == 0x2E
    assert protocol.encode_calibration(calibration.zero, calibration.one_g) == block


@pytest.mark.parametrize("block, words", [
    (bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2f"), "checksum"),
    (bytes(10), "checksum"),
    (bytes.fromhex("84 82 86 30 9f 9d 9f 02 40"), "9 bytes"),
    (protocol.encode_calibration((600, 600, 600), (500, 650, 650)), "not above zero"),
])
def test_corrupt_calibration_is_refused(block, words):
    with pytest.raises(ValueError, match=words):
        protocol.decode_calibration(block)


def test_public_accel_report_example():
    # "a1 31 40 20 86 8a a5" with the Bluetooth prefix a1 dropped.
    buttons, raw = protocol.decode_accel_report(bytes.fromhex("31 40 20 86 8a a5"))
    assert buttons == 0
    assert raw == (0x86 << 2 | 2, 0x8A << 2 | 2, 0xA5 << 2)
    assert protocol.encode_accel_report(buttons, raw) == bytes.fromhex("31 40 20 86 8a a5")


def test_accel_report_round_trip_every_low_bit():
    rng = np.random.default_rng(0)
    for _ in range(200):
        raw = (int(rng.integers(0, 1024)), int(rng.integers(0, 512)) * 2,
               int(rng.integers(0, 512)) * 2)
        buttons = int(rng.choice([0, BUTTON_B, BUTTON_A | BUTTON_LEFT, BUTTON_HOME | BUTTON_PLUS]))
        assert protocol.decode_accel_report(protocol.encode_accel_report(buttons, raw)) == (
            buttons, raw)


def test_counts_and_g():
    calibration = protocol.decode_calibration(protocol.REAL_CALIBRATION_BLOCK)
    np.testing.assert_allclose(calibration.counts_to_g([636, 628, 638]), [1, 1, 1])
    np.testing.assert_allclose(calibration.counts_to_g([531, 520, 536]), [0, 0, 0])
    counts = calibration.g_to_counts([[0.0, 0.0, 1.0], [10.0, -10.0, 0.5]])
    assert counts.tolist() == [[531, 520, 638], [1023, 0, 586]]
    assert protocol.Calibration.from_json(calibration.to_json()) == calibration


def test_output_reports():
    assert protocol.read_request(0x16, 10) == bytes.fromhex("17 00 00 00 16 00 0a")
    assert protocol.mode_report() == bytes.fromhex("12 04 31")
    assert protocol.mode_report(0x30, continuous=False) == bytes.fromhex("12 00 30")
    assert protocol.leds_report(protocol.LED_1) == bytes.fromhex("11 10")
    assert protocol.status_request() == bytes.fromhex("15 00")
    reply = protocol.encode_read_reply(0x16, protocol.REAL_CALIBRATION_BLOCK)
    assert len(reply) == 22 and reply[3] == 0x90
    assert protocol.decode_read_reply(reply) == (0x16, 10, 0, protocol.REAL_CALIBRATION_BLOCK)
