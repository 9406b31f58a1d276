"""The Wii Remote's HID reports, byte by byte: encoding and decoding.

Shared by the driver (``workbench.capture.wiimote``), the fake remote the tests
and the simulated source talk to (``workbench.capture.fakeremote``) and the
simulated remote (``workbench.capture.simulated``), so the three agree on every
bit. The facts come from WiiBrew, the Linux hid-wiimote driver and xwiimote;
the protocol is a handful of fixed-layout reports. Why this is written here
rather than taken from a library: docs/design.md.

Byte 0 of every buffer is the report id (hidapi strips the Bluetooth 0xA1/0xA2
prefix). Bit 0 of the first payload byte of every output report is rumble.

Glossary (shapes)
-----------------
raw     (3,) or (n, 3) int, the 10-bit accelerometer counts x, y, z (0..1023;
        y and z have no bit 0, so they are always even)
buttons int, the 16-bit mask ``B1 << 8 | B2`` masked with ``BUTTON_MASK``
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.capture.recording import BUTTON_MASK

VENDOR_ID = 0x057E
PRODUCT_IDS = (0x0306, 0x0330)  # RVL-CNT-01, RVL-CNT-01-TR (MotionPlus inside)
WII_U_PRO_MARKER = "-UC"        # 0x0330 is also the Wii U Pro controller: "...RVL-CNT-01-UC"

# Output reports (host -> remote)
OUT_LEDS = 0x11
OUT_MODE = 0x12
OUT_STATUS_REQUEST = 0x15
OUT_WRITE_MEMORY = 0x16
OUT_READ_MEMORY = 0x17
# Input reports (remote -> host)
IN_STATUS = 0x20
IN_READ_REPLY = 0x21
IN_ACK = 0x22
IN_BUTTONS = 0x30
IN_BUTTONS_ACCEL = 0x31

MODE_CONTINUOUS = 0x04
LED_1, LED_2, LED_3, LED_4 = 0x10, 0x20, 0x40, 0x80
SPACE_EEPROM = 0x00
SPACE_REGISTERS = 0x04

CALIBRATION_ADDRESS = 0x16
CALIBRATION_BACKUP_ADDRESS = 0x20
CALIBRATION_SIZE = 10
# Read-reply error codes (low nibble of byte 3 of report 0x21).
READ_OK, READ_WRITE_ONLY, READ_NO_SUCH_ADDRESS = 0, 7, 8

# Used when neither EEPROM copy is readable and valid: mid-scale zero for a
# 10-bit converter and about 104 counts per g, the middle of the range real
# remotes report (the xwiimote dump: 105, 108, 102).
DEFAULT_ZERO = (512, 512, 512)
DEFAULT_ONE_G = (616, 616, 616)

# The notes' real EEPROM dump at 0x16 (xwiimote doc/eeprom.dump).
REAL_CALIBRATION_BLOCK = bytes.fromhex("8482 8630 9f9d 9f02 402e")


@dataclass(frozen=True)
class Calibration:
    """Zero-g and one-g counts per axis, and where they came from.

    origin : "eeprom-0x16", "eeprom-0x20", "defaults" or anything a source names.
    """

    zero: tuple
    one_g: tuple
    origin: str = "defaults"

    def to_json(self) -> dict:
        return {"zero": list(self.zero), "one_g": list(self.one_g), "origin": self.origin}

    @classmethod
    def from_json(cls, data: dict) -> "Calibration":
        return cls(tuple(int(v) for v in data["zero"]), tuple(int(v) for v in data["one_g"]),
                   str(data.get("origin", "unknown")))

    def counts_to_g(self, raw) -> np.ndarray:
        """g = (raw - zero) / (one_g - zero), per axis. raw (..., 3) -> (..., 3) float."""
        zero = np.asarray(self.zero, dtype=np.float64)
        return (np.asarray(raw, dtype=np.float64) - zero) / (np.asarray(self.one_g) - zero)

    def g_to_counts(self, g) -> np.ndarray:
        """What the sensor reports for ``g`` (..., 3): rounded, clipped to 10 bits,
        bit 0 of y and z dropped as the remote does. Returns int64 (..., 3)."""
        zero = np.asarray(self.zero, dtype=np.float64)
        counts = np.rint(zero + np.asarray(g, dtype=np.float64) * (np.asarray(self.one_g) - zero))
        counts = np.clip(counts, 0, 1023).astype(np.int64)
        counts[..., 1:] &= ~1
        return counts


DEFAULT_CALIBRATION = Calibration(DEFAULT_ZERO, DEFAULT_ONE_G, "defaults")


def checksum(block) -> int:
    """(0x55 + sum of the first 9 bytes) & 0xFF."""
    return (0x55 + sum(block[:9])) & 0xFF


def decode_calibration(block, origin: str = "eeprom-0x16") -> Calibration:
    """Decode the 10-byte calibration block.

    Raises ValueError when the block is short, its checksum is wrong, or a
    one-g count is not above its zero (a block of 0xFF or 0x00 passes neither).
    """
    block = bytes(block)
    if len(block) != CALIBRATION_SIZE:
        raise ValueError(f"calibration block has {len(block)} bytes, expected {CALIBRATION_SIZE}")
    if checksum(block) != block[9]:
        raise ValueError(f"calibration checksum 0x{block[9]:02x} does not match "
                         f"0x{checksum(block):02x}")

    def three(high, low):
        return tuple(high[i] << 2 | (low >> (4 - 2 * i)) & 3 for i in range(3))

    zero, one_g = three(block[0:3], block[3]), three(block[4:7], block[7])
    if any(o <= z for z, o in zip(zero, one_g)):
        raise ValueError(f"calibration one_g {one_g} not above zero {zero}")
    return Calibration(zero, one_g, origin)


def encode_calibration(zero, one_g, byte8: int = 0x40) -> bytes:
    """The 10-byte block for ``zero`` and ``one_g`` (byte 8 is unused by the
    remote; real dumps hold 0x40 there), checksum included."""

    def three(values):
        high = [int(v) >> 2 for v in values]
        low = sum((int(v) & 3) << (4 - 2 * i) for i, v in enumerate(values))
        return high + [low]

    block = bytes(three(zero) + three(one_g) + [byte8 & 0xFF])
    return block + bytes([checksum(block)])


# ---------------------------------------------------------------------------
# Input reports


def decode_buttons(b1: int, b2: int) -> int:
    return ((b1 << 8) | b2) & BUTTON_MASK


def decode_accel_report(report) -> tuple[int, tuple]:
    """Report 0x31 ``[31, B1, B2, XX, YY, ZZ]`` -> (buttons, (x, y, z) raw counts)."""
    if len(report) < 6 or report[0] != IN_BUTTONS_ACCEL:
        raise ValueError(f"not a 0x31 report: {bytes(report[:6]).hex(' ')}")
    b1, b2, xx, yy, zz = report[1:6]
    x = xx << 2 | (b1 >> 5) & 3
    y = yy << 2 | (b2 >> 4) & 2
    z = zz << 2 | (b2 >> 5) & 2
    return decode_buttons(b1, b2), (x, y, z)


def encode_accel_report(buttons: int, raw) -> bytes:
    """Inverse of decode_accel_report (what the remote sends)."""
    x, y, z = (int(v) for v in raw)
    b1 = (buttons >> 8) & 0x1F | (x & 3) << 5
    b2 = buttons & 0x9F | (y & 2) << 4 | (z & 2) << 5
    return bytes([IN_BUTTONS_ACCEL, b1, b2, x >> 2, y >> 2, z >> 2])


def encode_buttons_report(buttons: int) -> bytes:
    return bytes([IN_BUTTONS, (buttons >> 8) & 0x1F, buttons & 0x9F])


def encode_status_report(buttons: int = 0, *, extension=False, battery_low=False,
                         leds: int = 0, battery: int = 0xC0) -> bytes:
    flags = (0x01 if battery_low else 0) | (0x02 if extension else 0) | (leds & 0xF0)
    return bytes([IN_STATUS, (buttons >> 8) & 0x1F, buttons & 0x9F, flags, 0, 0, battery & 0xFF])


def encode_read_reply(address: int, data: bytes = b"", error: int = READ_OK,
                      buttons: int = 0) -> bytes:
    """One 0x21 chunk (at most 16 data bytes, padded with zeros)."""
    size = max(len(data), 1)
    if size > 16:
        raise ValueError("a read reply chunk carries at most 16 bytes")
    return bytes([IN_READ_REPLY, (buttons >> 8) & 0x1F, buttons & 0x9F,
                  (size - 1) << 4 | error & 0x0F, (address >> 8) & 0xFF, address & 0xFF,
                  *data.ljust(16, b"\0")])


def decode_read_reply(report) -> tuple[int, int, int, bytes]:
    """0x21 -> (address low 16 bits, size, error, data bytes)."""
    size = (report[3] >> 4) + 1
    return (report[4] << 8 | report[5]), size, report[3] & 0x0F, bytes(report[6:6 + size])


def encode_ack(report_id: int, error: int = 0, buttons: int = 0) -> bytes:
    return bytes([IN_ACK, (buttons >> 8) & 0x1F, buttons & 0x9F, report_id, error])


# ---------------------------------------------------------------------------
# Output reports


def mode_report(mode: int = IN_BUTTONS_ACCEL, continuous: bool = True, rumble=False) -> bytes:
    return bytes([OUT_MODE, (MODE_CONTINUOUS if continuous else 0) | int(rumble), mode])


def leds_report(leds: int, rumble=False) -> bytes:
    return bytes([OUT_LEDS, (leds & 0xF0) | int(rumble)])


def status_request(rumble=False) -> bytes:
    return bytes([OUT_STATUS_REQUEST, int(rumble)])


def read_request(address: int, size: int, space: int = SPACE_EEPROM, rumble=False) -> bytes:
    """``[17, MM, A2, A1, A0, S1, S0]``: calibration is ``17 00 00 00 16 00 0A``."""
    return bytes([OUT_READ_MEMORY, space | int(rumble), (address >> 16) & 0xFF,
                  (address >> 8) & 0xFF, address & 0xFF, (size >> 8) & 0xFF, size & 0xFF])
