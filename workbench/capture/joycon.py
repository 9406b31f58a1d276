"""A Nintendo Joy-Con (or Pro Controller) as the handheld accelerometer, over hidapi.

The same interface as the Wii Remote driver (``workbench.capture.wiimote``):
``JoyCon.open()``, ``poll() -> Sample``, and ``ButtonRecorder`` records the
order in a background thread. Facts from Linux hid-nintendo: output report 0x01 carries a
subcommand, ``[01, counter 0..15, 00 01 40 40 00 01 40 40, subcommand, args]``;
subcommand 0x40 0x01 turns the IMU on, 0x03 0x30 selects the full report 0x30
(about 66 per second), 0x30 sets the player lights; replies come as report 0x21
(byte 13 acknowledges, byte 14 names the subcommand). Report 0x30 carries, from
byte 13, three IMU samples 5 ms apart: int16 little-endian accel x, y, z, then
gyro x, y, z; at the default +-8 g range an accel count is 1/4096 g (the notes'
0.000244). The samples are taken oldest first (hid-nintendo reads them so).

Buttons map onto the Wii Remote's mask so that the same recorder works: the
order is held with B on a right Joy-Con or Pro Controller, or with a shoulder
trigger (L, ZL, R, ZR) on either Joy-Con (a left Joy-Con has no B). A, the
d-pad, plus, minus and home map to their namesakes, X to one and Y to two.
Axes are the Joy-Con's own, not rotated to the Wii Remote's; the factory IMU
calibration in SPI flash is not read (the nominal scale is used, and said so).

Written here for the same reason as the Wii Remote driver (docs/design.md).
Not tried on hardware;
the tests drive it through ``fakeremote.FakeJoyCon``.
"""

from __future__ import annotations

import struct
from collections import deque

from workbench.capture import protocol as p
from workbench.capture.recording import (
    BUTTON_A, BUTTON_B, BUTTON_DOWN, BUTTON_HOME, BUTTON_LEFT, BUTTON_MINUS, BUTTON_ONE,
    BUTTON_PLUS, BUTTON_RIGHT, BUTTON_TWO, BUTTON_UP,
)
from workbench.capture.wiimote import HidController, RemoteInfo, Sample, WiimoteError, hid_backend

PRODUCTS = {0x2006: "Joy-Con (L)", 0x2007: "Joy-Con (R)", 0x2009: "Pro Controller"}
RUMBLE_NEUTRAL = bytes.fromhex("00 01 40 40 00 01 40 40")
OUTPUT_SUBCOMMAND = 0x01
IN_SUBCOMMAND_REPLY = 0x21
IN_FULL = 0x30
IN_SIMPLE = 0x3F
SUB_REPORT_MODE = 0x03
SUB_PLAYER_LIGHTS = 0x30
SUB_IMU = 0x40
REPORT_LENGTH = 49
SAMPLES_PER_REPORT = 3
SAMPLE_PERIOD_S = 0.005
COUNTS_PER_G = 4096
NOMINAL_RATE = 1.0 / SAMPLE_PERIOD_S
JOYCON_CALIBRATION = p.Calibration((0, 0, 0), (COUNTS_PER_G,) * 3, "nominal-8g")
UDEV_RULE_FILE = "/etc/udev/rules.d/70-joycon.rules"
UDEV_RULE = "".join(
    f'KERNEL=="hidraw*", KERNELS=="*057E:{pid:04X}*", MODE="0660", TAG+="uaccess"\n'
    for pid in PRODUCTS)
SILENCE_S = 0.08

# (report byte, bit) -> Wii Remote mask bit
BUTTON_MAP = {
    (3, 0x04): BUTTON_B, (3, 0x40): BUTTON_B, (3, 0x80): BUTTON_B,      # B, R, ZR
    (5, 0x40): BUTTON_B, (5, 0x80): BUTTON_B,                            # L, ZL
    (3, 0x08): BUTTON_A, (3, 0x02): BUTTON_ONE, (3, 0x01): BUTTON_TWO,   # A, X, Y
    (4, 0x01): BUTTON_MINUS, (4, 0x02): BUTTON_PLUS, (4, 0x10): BUTTON_HOME,
    (5, 0x01): BUTTON_DOWN, (5, 0x02): BUTTON_UP, (5, 0x04): BUTTON_RIGHT, (5, 0x08): BUTTON_LEFT,
}


def decode_buttons(report) -> int:
    """Bytes 3..5 of a 0x21/0x30 report -> the Wii-style button mask."""
    mask = 0
    for (index, bit), wii in BUTTON_MAP.items():
        if report[index] & bit:
            mask |= wii
    return mask


def encode_buttons(mask: int, product_id: int = 0x2007) -> bytes:
    """The three button bytes a controller sends for ``mask`` (B is the B button
    on a right Joy-Con or Pro Controller, ZL on a left Joy-Con)."""
    out = bytearray(3)
    for (index, bit), wii in BUTTON_MAP.items():
        if wii == BUTTON_B:
            continue
        if mask & wii:
            out[index - 3] |= bit
    if mask & BUTTON_B:
        if product_id == 0x2006:
            out[2] |= 0x80
        else:
            out[0] |= 0x04
    return bytes(out)


def decode_imu(report) -> list[tuple]:
    """The three accel samples (int16 x, y, z) of a 0x30 report, oldest first."""
    return [struct.unpack_from("<3h", bytes(report), 13 + 12 * i)
            for i in range(SAMPLES_PER_REPORT)]


def encode_full_report(timer: int, buttons: bytes, accel) -> bytes:
    """A 0x30 report: ``accel`` is three (x, y, z) int16 samples, gyro left at 0."""
    imu = b"".join(struct.pack("<3h3h", *(int(v) for v in sample), 0, 0, 0) for sample in accel)
    body = bytes([IN_FULL, timer & 0xFF, 0x8E]) + bytes(buttons) + bytes(6) + b"\x00" + imu
    return body.ljust(REPORT_LENGTH, b"\0")


def encode_subcommand_reply(timer: int, buttons: bytes, subcommand: int,
                            data: bytes = b"") -> bytes:
    body = (bytes([IN_SUBCOMMAND_REPLY, timer & 0xFF, 0x8E]) + bytes(buttons) + bytes(6)
            + b"\x00" + bytes([0x80, subcommand]) + data)
    return body.ljust(REPORT_LENGTH, b"\0")


def find_joycons(backend=None) -> list[RemoteInfo]:
    backend = hid_backend() if backend is None else backend
    found = []
    for product_id in PRODUCTS:
        for entry in backend.enumerate(p.VENDOR_ID, product_id):
            found.append(RemoteInfo(entry["path"], product_id,
                                    entry.get("product_string") or PRODUCTS[product_id],
                                    entry.get("serial_number") or "", entry.get("bus_type")))
    return found


class JoyCon(HidController):
    """One open Joy-Con or Pro Controller (parameters as wiimote.HidController)."""

    default_name = "Joy-Con (R)"
    default_product = 0x2007
    what = "Joy-Con"
    not_found = ("no Joy-Con found: pair it over Bluetooth (hold the sync button on its "
                 "rail), or use another source")
    udev_rule, udev_rule_file = UDEV_RULE, UDEV_RULE_FILE
    read_size = 64

    def __init__(self, device, info: RemoteInfo | None = None, **options):
        super().__init__(device, info, **options)
        self.calibration = JOYCON_CALIBRATION
        self.calibration_problems = ["factory IMU calibration not read: nominal 1/4096 g"]
        self.stats.update({"subcommand_replies": 0, "simple_reports": 0})
        self._counter = 0
        self._pending: deque = deque()

    @classmethod
    def find(cls, backend) -> list[RemoteInfo]:
        return find_joycons(backend)

    def initialise(self):
        """IMU on, full report 0x30, player light 1; each waits for its reply."""
        self._initialize_device()
        self.subcommand(SUB_IMU, b"\x01")
        self.subcommand(SUB_REPORT_MODE, bytes([IN_FULL]))
        self._last_mode = self.clock()
        self.stats["mode_sends"] += 1
        self.set_leds(p.LED_1)

    def subcommand(self, command: int, args: bytes = b"", wait: bool = True):
        """Send one subcommand; with ``wait``, read until its 0x21 reply."""
        report = (bytes([OUTPUT_SUBCOMMAND, self._counter]) + RUMBLE_NEUTRAL
                  + bytes([command]) + bytes(args))
        self._counter = (self._counter + 1) & 0x0F
        self.write(report.ljust(REPORT_LENGTH, b"\0"))
        if not wait:
            return None
        deadline = self.clock() + self.reply_timeout_s
        while self.clock() <= deadline:
            reply = self.read_report()
            if len(reply) > 14 and reply[0] == IN_SUBCOMMAND_REPLY and reply[14] == command:
                if not reply[13] & 0x80:
                    raise WiimoteError(f"the {self.name} refused subcommand 0x{command:02x}")
                return bytes(reply[15:])
            if reply:
                self._handle(reply)
        raise WiimoteError(f"no reply from the {self.name} to subcommand 0x{command:02x}")

    def set_leds(self, leds: int):
        """Wii LED masks (0x10..0x80) light players 1..4."""
        self.subcommand(SUB_PLAYER_LIGHTS, bytes([(leds >> 4) & 0x0F]), wait=False)
        self.leds = leds

    def _resend_mode(self):
        if self.clock() - self._last_mode >= SILENCE_S:
            self._last_mode = self.clock()
            if self._try(self.subcommand, SUB_REPORT_MODE, bytes([IN_FULL]), False):
                self.stats["mode_sends"] += 1

    def _handle(self, report):
        self.stats["reports"] += 1
        kind = report[0]
        if kind == IN_FULL and len(report) >= 13 + 12 * SAMPLES_PER_REPORT:
            self.buttons = decode_buttons(report)
            received = float(self.clock())
            self._last_data = received
            for index, raw in enumerate(decode_imu(report)):
                t = received - (SAMPLES_PER_REPORT - 1 - index) * SAMPLE_PERIOD_S
                t = max(t, self._last_t + 1e-6)
                self._last_t = t
                accel = tuple(float(v) for v in self.calibration.counts_to_g(raw))
                self._pending.append(Sample(t, accel, self.buttons, tuple(raw)))
                self.stats["samples"] += 1
            return
        if kind == IN_SUBCOMMAND_REPLY:
            self.stats["subcommand_replies"] += 1
        elif kind == IN_SIMPLE:
            self.stats["simple_reports"] += 1     # back in simple HID mode: ask again
            self._resend_mode()
        else:
            self.stats["other_reports"] += 1

    def poll(self, timeout_ms: int | None = None) -> Sample | None:
        """The next IMU sample (three come in each report), or None."""
        if self._pending:
            return self._pending.popleft()
        report = self.read_report(timeout_ms)
        if not report:
            if self._last_data is None or self.clock() - self._last_data >= SILENCE_S:
                self.stats["silences"] += 1
                self._resend_mode()
            return None
        self._handle(report)
        return self._pending.popleft() if self._pending else None

