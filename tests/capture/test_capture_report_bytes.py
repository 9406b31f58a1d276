"""Real report bytes, written out by hand from the protocol documentation, read by
the decoders and the drivers.

Nothing here builds a report with the project's own encoders: every byte string
is typed from the layouts the notes give (WiiBrew, hid-wiimote, xwiimote for the
Wii Remote; hid-nintendo and the reverse-engineering notes on the Joy-Con's
standard input report 0x30), so a decoder that reads a bit from the wrong place
fails here even when its encoder makes the same mistake.
"""

from __future__ import annotations

from collections import deque

import pytest

from workbench.capture import joycon, protocol
from workbench.capture.recording import (
    BUTTON_A, BUTTON_B, BUTTON_DOWN, BUTTON_HOME, BUTTON_LEFT, BUTTON_MINUS, BUTTON_ONE,
    BUTTON_PLUS, BUTTON_RIGHT, BUTTON_TWO, BUTTON_UP,
)
from workbench.capture.wiimote import Wiimote, WiimoteError

# --- Wii Remote -------------------------------------------------------------
# Core buttons, active high. First button byte (B1): 0x01 Left, 0x02 Right,
# 0x04 Down, 0x08 Up, 0x10 Plus. Second (B2): 0x01 Two, 0x02 One, 0x04 B, 0x08 A,
# 0x10 Minus, 0x80 Home. (B1, B2) -> the button.
WII_BUTTON_BYTES = [
    (0x01, 0x00, BUTTON_LEFT),
    (0x02, 0x00, BUTTON_RIGHT),
    (0x04, 0x00, BUTTON_DOWN),
    (0x08, 0x00, BUTTON_UP),
    (0x10, 0x00, BUTTON_PLUS),
    (0x00, 0x01, BUTTON_TWO),
    (0x00, 0x02, BUTTON_ONE),
    (0x00, 0x04, BUTTON_B),
    (0x00, 0x08, BUTTON_A),
    (0x00, 0x10, BUTTON_MINUS),
    (0x00, 0x80, BUTTON_HOME),
]
WII_BUTTON_IDS = ["left", "right", "down", "up", "plus", "two", "one", "B", "A", "minus", "home"]


@pytest.mark.parametrize("b1, b2, button", WII_BUTTON_BYTES, ids=WII_BUTTON_IDS)
def test_every_wii_button_bit_in_a_buttons_and_accel_report(b1, b2, button):
    # The remote lying flat at rest: XX YY ZZ = 0x80 0x80 0x9a, no low bits.
    report = bytes([0x31, b1, b2, 0x80, 0x80, 0x9A])
    buttons, raw = protocol.decode_accel_report(report)
    assert buttons == button
    assert raw == (0x200, 0x200, 0x268)


@pytest.mark.parametrize("b1, b2, button", WII_BUTTON_BYTES, ids=WII_BUTTON_IDS)
def test_every_wii_button_bit_in_the_other_reports(b1, b2, button):
    assert protocol.decode_buttons(b1, b2) == button
    # The same two bytes lead the 0x30, 0x20, 0x21 and 0x22 reports: the driver
    # keeps them whatever the report.
    for report in (bytes([0x30, b1, b2]),
                   bytes([0x20, b1, b2, 0x00, 0x00, 0x00, 0xC8]),
                   bytes([0x22, b1, b2, 0x12, 0x00])):
        remote = Wiimote(ScriptedDevice([report]), clock=FakeClock())
        assert remote.poll() is None
        assert remote.buttons == button


def test_all_wii_buttons_at_once_and_none():
    assert protocol.decode_buttons(0x1F, 0x9F) == (
        BUTTON_LEFT | BUTTON_RIGHT | BUTTON_DOWN | BUTTON_UP | BUTTON_PLUS | BUTTON_TWO
        | BUTTON_ONE | BUTTON_B | BUTTON_A | BUTTON_MINUS | BUTTON_HOME)
    # Bits 0x20 and 0x40 of both bytes are accelerometer bits, never buttons.
    assert protocol.decode_buttons(0x60, 0x60) == 0
    assert protocol.decode_accel_report(bytes([0x31, 0x60, 0x60, 0, 0, 0])) == (0, (3, 2, 2))


# (report, (x, y, z)): x = XX << 2 | B1 bits 5-6; y = YY << 2 | B2 bit 5 as bit 1;
# z = ZZ << 2 | B2 bit 6 as bit 1. y and z have no bit 0.
ACCEL_REPORTS = [
    ("31 00 00 00 00 00", (0, 0, 0)),                      # every axis at its lowest
    ("31 60 60 ff ff ff", (1023, 1022, 1022)),             # every axis at its highest
    ("31 60 00 ff 00 00", (1023, 0, 0)),
    ("31 20 00 00 00 00", (1, 0, 0)),                      # x bit 0 from B1 0x20
    ("31 40 00 00 00 00", (2, 0, 0)),                      # x bit 1 from B1 0x40
    ("31 00 20 00 00 00", (0, 2, 0)),                      # y bit 1 from B2 0x20
    ("31 00 40 00 00 00", (0, 0, 2)),                      # z bit 1 from B2 0x40
    ("31 00 00 01 00 00", (4, 0, 0)),                      # XX is the high 8 bits
    ("31 00 00 00 01 00", (0, 4, 0)),
    ("31 00 00 00 00 01", (0, 0, 4)),
    ("31 00 00 80 00 00", (512, 0, 0)),
    ("31 40 20 86 8a a5", (538, 554, 660)),                # the public example
    ("31 64 24 86 8a a5", (539, 554, 660)),                # same, with B held and Down
]


@pytest.mark.parametrize("hexbytes, raw", ACCEL_REPORTS)
def test_accelerometer_counts_and_their_low_bits(hexbytes, raw):
    buttons, decoded = protocol.decode_accel_report(bytes.fromhex(hexbytes))
    assert decoded == raw
    expected_buttons = BUTTON_B | BUTTON_DOWN if hexbytes.startswith("31 64 24") else 0
    assert buttons == expected_buttons


def test_low_bits_never_leak_into_buttons_and_buttons_never_into_counts():
    # B1 = 0x7f: Left Right Down Up Plus and x's two low bits; B2 = 0xff: every
    # B2 button and y's and z's low bits.
    buttons, raw = protocol.decode_accel_report(bytes.fromhex("31 7f ff 10 20 30"))
    assert buttons == 0x1F9F
    assert raw == (0x10 << 2 | 3, 0x20 << 2 | 2, 0x30 << 2 | 2)


def test_short_or_foreign_accel_report_is_refused():
    with pytest.raises(ValueError, match="not a 0x31"):
        protocol.decode_accel_report(bytes.fromhex("31 00 00 80 80"))
    with pytest.raises(ValueError, match="not a 0x31"):
        protocol.decode_accel_report(bytes.fromhex("30 00 00 80 80 80"))


def test_driver_turns_a_real_report_into_g_with_the_real_calibration():
    remote = Wiimote(ScriptedDevice([bytes.fromhex("31 00 04 9f 9d 86")]), clock=FakeClock())
    remote.calibration = protocol.decode_calibration(bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e"))
    sample = remote.poll()
    # zero = (531, 520, 536), one_g = (636, 628, 638); raw = (636, 628, 536).
    assert sample.raw == (636, 628, 536)
    assert sample.accel == pytest.approx((1.0, 1.0, 0.0))
    assert sample.buttons == BUTTON_B


# Read replies 0x21: [21, B1, B2, SE, AH, AL, D0..D15], size = SE >> 4 + 1, error = SE & 0x0F.
READ_REPLY_OK = bytes.fromhex("21 00 00 90 00 16 84 82 86 30 9f 9d 9f 02 40 2e 00 00 00 00 00 00")


def test_read_reply_fields():
    assert protocol.decode_read_reply(READ_REPLY_OK) == (
        0x0016, 10, 0, bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e"))
    full = bytes.fromhex("21 00 00 f0 12 34") + bytes(range(16))
    assert protocol.decode_read_reply(full) == (0x1234, 16, 0, bytes(range(16)))
    single = bytes.fromhex("21 00 00 00 00 20 aa") + bytes(15)
    assert protocol.decode_read_reply(single) == (0x0020, 1, 0, b"\xaa")
    assert protocol.decode_read_reply(bytes.fromhex("21 00 00 07 00 16") + bytes(16))[2] == 7
    assert protocol.decode_read_reply(bytes.fromhex("21 00 00 08 00 16") + bytes(16))[2] == 8
    # The button bytes of a read reply are buttons (B held while calibrating).
    with_b = bytes.fromhex("21 00 04 90 00 16") + READ_REPLY_OK[6:]
    assert protocol.decode_buttons(with_b[1], with_b[2]) == BUTTON_B


def test_calibration_read_from_real_reply_bytes():
    device = ScriptedDevice([READ_REPLY_OK])
    remote = Wiimote(device, clock=FakeClock())
    calibration = remote.read_calibration()
    assert device.written[0] == bytes.fromhex("17 00 00 00 16 00 0a")
    assert (calibration.zero, calibration.one_g, calibration.origin) == (
        (531, 520, 536), (636, 628, 638), "eeprom-0x16")


def test_calibration_falls_back_to_the_backup_copy_on_a_write_only_error():
    backup = bytes.fromhex("21 00 00 90 00 20 84 82 86 30 9f 9d 9f 02 40 2e") + bytes(6)
    device = ScriptedDevice([bytes.fromhex("21 00 00 07 00 16") + bytes(16), backup])
    remote = Wiimote(device, clock=FakeClock())
    calibration = remote.read_calibration()
    assert device.written == [bytes.fromhex("17 00 00 00 16 00 0a"),
                              bytes.fromhex("17 00 00 00 20 00 0a")]
    assert calibration.origin == "eeprom-0x20" and calibration.zero == (531, 520, 536)
    assert "error 7" in remote.calibration_problems[0]


def test_a_read_reply_for_another_address_is_not_taken_for_ours():
    foreign = bytes.fromhex("21 00 00 f0 00 fa") + bytes(16)     # hid-wiimote's own probe
    device = ScriptedDevice([foreign, READ_REPLY_OK])
    remote = Wiimote(device, clock=FakeClock())
    assert remote.read_memory(0x16, 10) == bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e")
    assert remote.stats["foreign_replies"] == 1


def test_a_long_read_arrives_in_chunks():
    first = bytes.fromhex("21 00 00 f0 00 00") + bytes(range(16))
    second = bytes.fromhex("21 00 00 30 00 10") + bytes(range(16, 20)) + bytes(12)
    remote = Wiimote(ScriptedDevice([first, second]), clock=FakeClock())
    assert remote.read_memory(0x0000, 20) == bytes(range(20))


def test_status_report_makes_the_driver_set_its_mode_again():
    # [20, B1, B2, LF, 00, 00, VV]: LF 0x02 = an extension was plugged in, LED 1 lit.
    device = ScriptedDevice([bytes.fromhex("20 00 08 12 00 00 c8")])
    remote = Wiimote(device, clock=FakeClock())
    assert remote.poll() is None
    assert remote.buttons == BUTTON_A
    assert remote.stats["status_reports"] == 1
    assert device.written == [bytes.fromhex("12 04 31")]


def test_acknowledge_with_an_error_is_counted():
    device = ScriptedDevice([bytes.fromhex("22 00 00 12 00"), bytes.fromhex("22 00 00 11 03")])
    remote = Wiimote(device, clock=FakeClock())
    remote.poll()
    remote.poll()
    assert remote.stats["acks"] == 2 and remote.stats["ack_errors"] == 1


def test_calibration_block_layout_from_the_notes():
    # zero x = 0x84 << 2 | (0x30 >> 4) & 3 = 531, y = 0x82 << 2 | (0x30 >> 2) & 3 = 520,
    # z = 0x86 << 2 | 0x30 & 3 = 536; one_g likewise with b7 = 0x02.
    calibration = protocol.decode_calibration(bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e"))
    assert calibration.zero == (531, 520, 536) and calibration.one_g == (636, 628, 638)
    # Each low-bit pair of byte 3 on its own: --XXYYZZ.
    for low, expected in ((0x10, (1, 0, 0)), (0x20, (2, 0, 0)), (0x04, (0, 1, 0)),
                          (0x08, (0, 2, 0)), (0x01, (0, 0, 1)), (0x02, (0, 0, 2))):
        block = bytes([0x80, 0x80, 0x80, low, 0xA0, 0xA0, 0xA0, 0x00, 0x40])
        block += bytes([(0x55 + sum(block)) & 0xFF])
        zero = protocol.decode_calibration(block).zero
        assert tuple(z - 512 for z in zero) == expected


# --- Joy-Con ----------------------------------------------------------------
# Standard input report 0x30 (49 bytes): 0 id, 1 timer, 2 battery/connection,
# 3 right buttons (0x01 Y, 0x02 X, 0x04 B, 0x08 A, 0x10 SR, 0x20 SL, 0x40 R, 0x80 ZR),
# 4 shared (0x01 Minus, 0x02 Plus, 0x04 R-stick, 0x08 L-stick, 0x10 Home, 0x20 Capture),
# 5 left (0x01 Down, 0x02 Up, 0x04 Right, 0x08 Left, 0x10 SR, 0x20 SL, 0x40 L, 0x80 ZL),
# 6-8 and 9-11 the sticks, 12 vibration, 13-48 three IMU samples of int16 LE
# accel x, y, z then gyro x, y, z.
JOYCON_BUTTON_BYTES = [
    ((0x01, 0, 0), BUTTON_TWO, "Y"),
    ((0x02, 0, 0), BUTTON_ONE, "X"),
    ((0x04, 0, 0), BUTTON_B, "B"),
    ((0x08, 0, 0), BUTTON_A, "A"),
    ((0x40, 0, 0), BUTTON_B, "R"),
    ((0x80, 0, 0), BUTTON_B, "ZR"),
    ((0x10, 0, 0), 0, "right SR"),
    ((0x20, 0, 0), 0, "right SL"),
    ((0, 0x01, 0), BUTTON_MINUS, "minus"),
    ((0, 0x02, 0), BUTTON_PLUS, "plus"),
    ((0, 0x04, 0), 0, "right stick"),
    ((0, 0x08, 0), 0, "left stick"),
    ((0, 0x10, 0), BUTTON_HOME, "home"),
    ((0, 0x20, 0), 0, "capture"),
    ((0, 0x80, 0), 0, "charging grip"),
    ((0, 0, 0x01), BUTTON_DOWN, "down"),
    ((0, 0, 0x02), BUTTON_UP, "up"),
    ((0, 0, 0x04), BUTTON_RIGHT, "right"),
    ((0, 0, 0x08), BUTTON_LEFT, "left"),
    ((0, 0, 0x10), 0, "left SR"),
    ((0, 0, 0x20), 0, "left SL"),
    ((0, 0, 0x40), BUTTON_B, "L"),
    ((0, 0, 0x80), BUTTON_B, "ZL"),
]

# A right Joy-Con lying flat: accel (0, 0, +1 g) = 0x1000 counts on z; gyro still.
FLAT_SAMPLE = bytes.fromhex("0000 0000 0010 0000 0000 0000")


def joycon_report(buttons=(0, 0, 0), samples=(FLAT_SAMPLE,) * 3) -> bytes:
    head = bytes([0x30, 0x5A, 0x8E, *buttons]) + bytes.fromhex("00 08 80 00 08 80 0c")
    report = head + b"".join(samples)
    assert len(report) == 49
    return report


@pytest.mark.parametrize("buttons, button, name", JOYCON_BUTTON_BYTES,
                         ids=[name for _, _, name in JOYCON_BUTTON_BYTES])
def test_every_joycon_button_bit(buttons, button, name):
    assert joycon.decode_buttons(joycon_report(buttons)) == button


def test_joycon_imu_samples_and_extremes():
    samples = (bytes.fromhex("0100 feff 0010 0000 0000 0000"),      # (1, -2, 4096)
               bytes.fromhex("0080 ff7f 0000 3412 0000 0000"),      # (-32768, 32767, 0), gyro x 0x1234
               bytes.fromhex("00f0 0000 00f0 ffff ffff ffff"))      # (-4096, 0, -4096)
    assert joycon.decode_imu(joycon_report(samples=samples)) == [
        (1, -2, 4096), (-32768, 32767, 0), (-4096, 0, -4096)]


def test_joycon_driver_reads_three_samples_in_order_and_in_g():
    samples = (bytes.fromhex("0008 0000 0010 0000 0000 0000"),      # x +0.5 g
               bytes.fromhex("0000 0000 0010 0000 0000 0000"),
               bytes.fromhex("00f8 0000 0010 0000 0000 0000"))      # x -0.5 g
    clock = FakeClock(1.0)
    device = ScriptedDevice([joycon_report((0x04, 0, 0), samples)])
    controller = joycon.JoyCon(device, clock=clock)
    got = [controller.poll(), controller.poll(), controller.poll()]
    assert [s.raw for s in got] == [(2048, 0, 4096), (0, 0, 4096), (-2048, 0, 4096)]
    assert [s.accel for s in got] == [(0.5, 0.0, 1.0), (0.0, 0.0, 1.0), (-0.5, 0.0, 1.0)]
    assert all(s.buttons == BUTTON_B for s in got)
    # Oldest first, 5 ms apart, the newest stamped when the report arrived.
    assert [s.t for s in got] == pytest.approx([0.990, 0.995, 1.000])


def test_joycon_subcommand_reply_bytes():
    # 0x21 reply: bytes 0-12 as a standard report, 13 = ACK (0x80 bit set), 14 = the
    # subcommand answered, 15.. its data.
    ack = joycon_report()[:13] + bytes([0x80, 0x40]) + bytes(34)
    ack = bytes([0x21]) + ack[1:]
    device = ScriptedDevice([ack])
    controller = joycon.JoyCon(device, clock=FakeClock())
    assert controller.subcommand(0x40, b"\x01") == bytes(34)
    assert device.written[0][:12] == bytes.fromhex("01 00 00 01 40 40 00 01 40 40 40 01")
    refused = bytes([0x21]) + joycon_report()[1:13] + bytes([0x00, 0x40]) + bytes(34)
    controller = joycon.JoyCon(ScriptedDevice([refused]), clock=FakeClock())
    with pytest.raises(WiimoteError, match="refused subcommand 0x40"):
        controller.subcommand(0x40, b"\x01")


# --- a device that plays back fixed bytes -------------------------------------


class FakeClock:
    def __init__(self, start: float = 0.0):
        self.now = start

    def __call__(self) -> float:
        return self.now


class ScriptedDevice:
    """The hidapi device surface, reading the given reports in order and then
    nothing (a driver still waiting after many empty reads fails the test)."""

    def __init__(self, reports):
        self.reports = deque(bytes(r) for r in reports)
        self.written: list[bytes] = []
        self.empty_reads = 0

    def read(self, max_length: int, timeout_ms: int = 0) -> list:
        if self.reports:
            return list(self.reports.popleft()[:max_length])
        self.empty_reads += 1
        assert self.empty_reads < 100, "the driver kept reading after the last report"
        return []

    def write(self, data) -> int:
        self.written.append(bytes(data))
        return len(data)

    def close(self):
        pass

    def error(self):
        return ""


# --- the encoders the fake remote speaks with, against the same hand-typed bytes ---


def test_encoders_write_the_documented_bytes():
    everything = 0x1F9F     # every button
    assert protocol.encode_buttons_report(everything) == bytes.fromhex("30 1f 9f")
    assert protocol.encode_buttons_report(BUTTON_B | BUTTON_UP) == bytes.fromhex("30 08 04")
    assert protocol.encode_status_report() == bytes.fromhex("20 00 00 00 00 00 c0")
    assert protocol.encode_status_report(everything, extension=True, battery_low=True,
                                         leds=0x1F, battery=0x1C8) == bytes.fromhex(
        "20 1f 9f 13 00 00 c8")
    assert protocol.encode_status_report(BUTTON_HOME, extension=True) == bytes.fromhex(
        "20 00 80 02 00 00 c0")
    assert protocol.encode_status_report(battery_low=True) == bytes.fromhex("20 00 00 01 00 00 c0")
    assert protocol.encode_ack(0x12) == bytes.fromhex("22 00 00 12 00")
    assert protocol.encode_ack(0x11, 3, everything) == bytes.fromhex("22 1f 9f 11 03")
    assert protocol.encode_read_reply(0x0016) == bytes.fromhex("21 00 00 00 00 16") + bytes(16)
    assert protocol.encode_read_reply(0x1234, bytes(range(16)), 0, everything) == (
        bytes.fromhex("21 1f 9f f0 12 34") + bytes(range(16)))
    assert protocol.encode_read_reply(0xABCDEF, b"\x07", protocol.READ_NO_SUCH_ADDRESS) == (
        bytes.fromhex("21 00 00 08 cd ef 07") + bytes(15))
    assert protocol.encode_status_report(leds=0x11) == bytes.fromhex("20 00 00 10 00 00 c0")
    with pytest.raises(ValueError, match="^a read reply chunk carries at most 16 bytes$"):
        protocol.encode_read_reply(0, bytes(17))


def test_encoded_accel_report_drops_the_bits_y_and_z_do_not_have():
    # y and z have no bit 0: an odd count must not leak into Minus (0x10) or y's bit.
    assert protocol.encode_accel_report(0, (0, 1, 1)) == bytes.fromhex("31 00 00 00 00 00")
    assert protocol.encode_accel_report(0, (3, 2, 2)) == bytes.fromhex("31 60 60 00 00 00")
    assert protocol.encode_accel_report(BUTTON_B | BUTTON_DOWN, (539, 554, 660)) == (
        bytes.fromhex("31 64 24 86 8a a5"))


def test_output_reports_carry_every_address_and_size_byte():
    assert protocol.read_request(0xA40020, 0x0106) == bytes.fromhex("17 00 a4 00 20 01 06")
    assert protocol.read_request(0x12345, 0x0203, protocol.SPACE_REGISTERS) == bytes.fromhex(
        "17 04 01 23 45 02 03")
    assert protocol.read_request(0x16, 10, rumble=True) == bytes.fromhex("17 01 00 00 16 00 0a")
    assert protocol.leds_report(0xFF) == bytes.fromhex("11 f0")
    assert protocol.leds_report(protocol.LED_4, rumble=True) == bytes.fromhex("11 81")
    assert protocol.mode_report(rumble=True) == bytes.fromhex("12 05 31")
    assert protocol.status_request(rumble=True) == bytes.fromhex("15 01")


def test_accel_report_with_trailing_bytes_and_the_refusal_message():
    # hidapi may hand over a longer buffer: only bytes 1..5 count.
    assert protocol.decode_accel_report(bytes.fromhex("31 00 04 80 80 9a 00 00")) == (
        BUTTON_B, (0x200, 0x200, 0x268))
    with pytest.raises(ValueError, match=r"^not a 0x31 report: 30 00 00 80 80 80$"):
        protocol.decode_accel_report(bytes.fromhex("30 00 00 80 80 80 99 99"))


def test_calibration_with_one_g_equal_to_zero_is_refused_and_origin_named():
    block = bytes([0x80, 0x80, 0x80, 0x00, 0x80, 0xA0, 0xA0, 0x00, 0x40])
    block += bytes([(0x55 + sum(block)) & 0xFF])
    with pytest.raises(ValueError, match=r"one_g \(512, 640, 640\) not above zero \(512, 512, 512\)"):
        protocol.decode_calibration(block)
    assert protocol.decode_calibration(bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e")).origin == (
        "eeprom-0x16")
    assert protocol.Calibration.from_json({"zero": [1, 2, 3], "one_g": [4, 5, 6]}).origin == "unknown"


def test_counts_below_zero_g_clip_at_zero_on_every_axis():
    calibration = protocol.decode_calibration(bytes.fromhex("84 82 86 30 9f 9d 9f 02 40 2e"))
    assert calibration.g_to_counts([-10.0, -10.0, -10.0]).tolist() == [0, 0, 0]
    assert calibration.g_to_counts([0.0, 1.0, 0.0]).tolist() == [531, 628, 536]
    # 521 and 537 counts would need bit 0 on y and z, which the remote does not send.
    assert calibration.g_to_counts([1 / 105, 1 / 108, 1 / 102]).tolist() == [532, 520, 536]
