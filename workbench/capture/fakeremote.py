"""A Wii Remote in software, behind the same surface as hidapi's ``hidraw``/``hid`` modules.

The driver (``workbench.capture.wiimote``) cannot tell it from a remote: it
enumerates, opens by path, takes output reports as bytes and returns input
reports as lists of ints, byte for byte as ``workbench.capture.protocol`` lays them out.
It answers 0x15 with 0x20, 0x17 with 0x21 chunks from its EEPROM, switches its
reporting mode on 0x12 (continuous or on change), lights LEDs on 0x11, acknowledges
with 0x22, and streams 0x30/0x31 reports at 100 Hz from a stream of raw counts and
buttons (``workbench.capture.simulated.SimulatedStream`` or any arrays).

It can be told to misbehave the way real remotes and hosts do (``Faults``):
unsolicited status reports (after which data reports stop until 0x12 comes
again), read replies nobody asked for, ``write`` returning -1, a disconnect in the
middle of a stream, a /dev/hidraw node the user may not open, and the Linux
hid-wiimote kernel driver bound at the same time (it answers each status report
by setting its own buttons-only mode and probes for a MotionPlus every 4 s).

This is used by the tests and by the simulated source, so that the driver code
runs for real without hardware. It is written by hand because no library
emulates a Wii Remote at the HID-report level (the machine has no /dev/uhid to
create a real virtual device, see the notes).

Time: with ``realtime=False`` (the default) the remote keeps a virtual clock,
``now()``, that advances by one sample period per data report and by the read
timeout when it has nothing to send, so tests run as fast as the CPU allows;
pass ``clock=remote.now`` to the driver. With ``realtime=True`` reads block
until the next report is due on the monotonic clock.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from workbench.capture import protocol as p

# hidapi's own words when open fails on an unreadable /dev/hidraw node.
PERMISSION_MESSAGE = "Failed to open a device with path '{path}': Permission denied"


@dataclass
class Faults:
    """What the fake remote does wrong. Sample indices count data reports of the stream.

    write_failures : the first N writes return -1 (and do nothing)
    writes_always_fail : every write returns -1
    status_at : indices before which an unsolicited 0x20 arrives (an extension
        plugged or unplugged); data reports then stop until 0x12 is sent again
    foreign_replies_at : indices before which a 0x21 for an address nobody read arrives
    foreign_reply_during_calibration : a foreign 0x21 and a 0x20 come before the
        calibration reply
    calibration_read_error : EEPROM reads of the calibration answer error 8
    disconnect_at : from this index on, read raises OSError (the remote is gone)
    kernel_driver : hid-wiimote is bound too: two reports after every 0x20 it sets
        mode 0x30 (buttons only, not continuous), and every 4 s its MotionPlus probe
        makes the remote send a 0x21 (error 7) and a 0x22 nobody here asked for
    permission_denied : open_path fails like hidapi on a root-only /dev/hidraw node
    """

    write_failures: int = 0
    writes_always_fail: bool = False
    status_at: tuple = ()
    foreign_replies_at: tuple = ()
    foreign_reply_during_calibration: bool = False
    calibration_read_error: bool = False
    disconnect_at: int | None = None
    kernel_driver: bool = False
    permission_denied: bool = False


@dataclass
class _Stream:
    raw: np.ndarray
    buttons: np.ndarray
    rate: float


def _accept_write(fake, data: bytes) -> bool:
    """The write faults shared by the fakes: gone, or told to refuse (hidapi's -1)."""
    if not fake.connected:
        return False
    fake._writes += 1
    if fake.faults.writes_always_fail or fake._writes <= fake.faults.write_failures:
        fake.writes_refused += 1
        return False
    fake.written.append(data)
    return True


class FakeRemote:
    """The remote's hardware: memory, mode, LEDs, and its stream of samples.

    Parameters
    ----------
    raw : array (n, 3) of 10-bit counts, or None for a remote lying flat at rest
    buttons : array (n,) of button masks (zeros by default)
    rate : reports per second (100)
    calibration_block, backup_block : the 10 bytes at EEPROM 0x16 and 0x20
        (both the real dump of the notes by default)
    product_id, product_string, path, serial : what enumeration shows
    faults : Faults
    realtime : see the module docstring
    """

    def __init__(self, raw=None, buttons=None, *, rate: float = 100.0,
                 calibration_block: bytes = p.REAL_CALIBRATION_BLOCK,
                 backup_block: bytes | None = None, product_id: int = 0x0306,
                 product_string: str = "Nintendo RVL-CNT-01", path: bytes = b"/dev/hidraw0",
                 serial: str = "00:1f:32:aa:bb:cc", faults: Faults | None = None,
                 realtime: bool = False):
        if raw is None:
            calibration = p.decode_calibration(p.REAL_CALIBRATION_BLOCK)
            raw = np.tile(calibration.g_to_counts([0.0, 0.0, 1.0]), (1, 1))
        raw = np.asarray(raw, dtype=np.int64).reshape(-1, 3)
        buttons = (np.zeros(raw.shape[0], dtype=np.int64) if buttons is None
                   else np.asarray(buttons, dtype=np.int64).reshape(-1))
        self.stream = _Stream(raw, buttons, float(rate))
        self.eeprom = bytearray(0x40)
        self.eeprom[p.CALIBRATION_ADDRESS:p.CALIBRATION_ADDRESS + 10] = calibration_block
        backup = calibration_block if backup_block is None else backup_block
        self.eeprom[p.CALIBRATION_BACKUP_ADDRESS:p.CALIBRATION_BACKUP_ADDRESS + 10] = backup
        self.product_id = product_id
        self.product_string = product_string
        self.path = path
        self.serial = serial
        self.faults = faults or Faults()
        self.realtime = realtime
        # State a real remote has.
        self.mode = p.IN_BUTTONS
        self.continuous = False
        self.leds = 0
        self.rumble = False
        self.reporting = True        # False after an unsolicited 0x20 until 0x12 arrives
        self.connected = True
        # What the test can look at.
        self.written: list[bytes] = []
        self.writes_refused = 0
        self.opened = 0
        self.led_history: list[int] = []
        self.mode_history: list[tuple] = []
        # Internals.
        self._pending: deque = deque()
        self._next = 0               # next stream index to send
        self._started = False        # the stream starts with the first 0x31 report
        self._clock = 0.0
        self._t0 = None
        self._stream_origin = 0.0
        self._last_buttons = 0
        self._kernel_countdown = None
        self._next_probe = 4.0
        self._fired: set = set()
        self._writes = 0

    # -- time ---------------------------------------------------------------

    def now(self) -> float:
        """Seconds since the remote was opened (virtual or monotonic)."""
        if self.realtime:
            return 0.0 if self._t0 is None else time.monotonic() - self._t0
        return self._clock

    def _sample(self, index: int) -> tuple[int, np.ndarray]:
        stream = self.stream
        if index < stream.raw.shape[0]:
            return int(stream.buttons[index]), stream.raw[index]
        return 0, stream.raw[-1]     # after the stream: at rest, no button

    @property
    def buttons(self) -> int:
        return self._sample(self._next)[0] if self._started else 0

    # -- host -> remote -------------------------------------------------------

    def write(self, data) -> int:
        data = bytes(data)
        if not _accept_write(self, data):
            return -1
        if len(data) < 2:
            return len(data)
        report, flags = data[0], data[1]
        self.rumble = bool(flags & 1)
        if report == p.OUT_LEDS:
            self.leds = flags & 0xF0
            self.led_history.append(self.leds)
        elif report == p.OUT_MODE and len(data) >= 3:
            self._set_mode(data[2], bool(flags & p.MODE_CONTINUOUS))
            self._pending.append(p.encode_ack(p.OUT_MODE, 0, self.buttons))
        elif report == p.OUT_STATUS_REQUEST:
            self._pending.append(self._status())
            if self.faults.kernel_driver:   # hid-wiimote answers every 0x20 with its mode
                self._kernel_countdown = 2
        elif report == p.OUT_READ_MEMORY and len(data) >= 7:
            self._read_memory(flags & 0xFE, data[2] << 16 | data[3] << 8 | data[4],
                              data[5] << 8 | data[6])
        else:
            self._pending.append(p.encode_ack(report, 0, self.buttons))
        return len(data)

    def _set_mode(self, mode: int, continuous: bool):
        self.mode, self.continuous, self.reporting = mode, continuous, True
        self.mode_history.append((mode, continuous))
        if mode == p.IN_BUTTONS_ACCEL and not self._started:
            self._started = True
            self._next = 0
            self._stream_origin = self.now()

    def _status(self) -> bytes:
        return p.encode_status_report(self.buttons, leds=self.leds)

    def _read_memory(self, space: int, address: int, size: int):
        faults = self.faults
        if faults.foreign_reply_during_calibration and "calibration" not in self._fired:
            self._fired.add("calibration")
            self._pending.append(p.encode_read_reply(0x00FA, b"", p.READ_NO_SUCH_ADDRESS))
            self._pending.append(p.encode_status_report(self.buttons, leds=self.leds))
        calibration_range = address in (p.CALIBRATION_ADDRESS, p.CALIBRATION_BACKUP_ADDRESS)
        if space != p.SPACE_EEPROM or address + size > len(self.eeprom) or (
                faults.calibration_read_error and calibration_range):
            self._pending.append(p.encode_read_reply(address & 0xFFFF, b"",
                                                     p.READ_NO_SUCH_ADDRESS, self.buttons))
            return
        for offset in range(0, size, 16):
            chunk = bytes(self.eeprom[address + offset:address + min(size, offset + 16)])
            self._pending.append(p.encode_read_reply((address + offset) & 0xFFFF, chunk,
                                                     p.READ_OK, self.buttons))

    # -- remote -> host -------------------------------------------------------

    def read(self, max_length: int, timeout_ms: int) -> list:
        if not self.connected:
            raise OSError("read error")
        if self._t0 is None:
            self._t0 = time.monotonic()
        self._inject_faults()
        if not self.connected:
            raise OSError("read error")
        if self._pending:
            return list(self._pending.popleft()[:max_length])
        report = self._data_report(timeout_ms)
        return [] if report is None else list(report[:max_length])

    def _inject_faults(self):
        faults, index = self.faults, self._next
        if not self._started:
            return
        if faults.disconnect_at is not None and index >= faults.disconnect_at:
            self.connected = False
            return
        for name, indices in (("status", faults.status_at),
                              ("foreign", faults.foreign_replies_at)):
            for at in indices:
                if index < at or (name, at) in self._fired:
                    continue
                self._fired.add((name, at))
                if name == "status":
                    self._pending.append(self._status())
                    self.reporting = False
                    if faults.kernel_driver:
                        self._kernel_countdown = 2
                else:
                    self._pending.append(p.encode_read_reply(0x0020, b"\x12\x34", p.READ_OK,
                                                             self.buttons))
        if faults.kernel_driver and self.now() >= self._next_probe:
            # hid-wiimote's MotionPlus probe: it writes 0x55 to 0xA600F0, reads 0xA600FA.
            self._next_probe += 4.0
            self._pending.append(p.encode_ack(p.OUT_WRITE_MEMORY, 0, self.buttons))
            self._pending.append(p.encode_read_reply(0x00FA, b"", p.READ_WRITE_ONLY,
                                                     self.buttons))

    def _wait(self, due: float, timeout_ms: int) -> bool:
        """Wait until ``due`` (stream seconds) or the timeout; True when due."""
        if not self.realtime:
            return True
        remaining = due - self.now()
        if remaining > timeout_ms / 1000.0:
            time.sleep(max(timeout_ms, 0) / 1000.0)
            return False
        if remaining > 0:
            time.sleep(remaining)
        return True

    def _idle(self, timeout_ms: int):
        if self.realtime:
            time.sleep(max(timeout_ms, 1) / 1000.0)
        else:
            self._clock += max(timeout_ms, 1) / 1000.0
        if self._started:   # samples keep coming from the hand while nothing is sent
            self._next = max(self._next, math.ceil(self._stream_time() * self.stream.rate))

    def _stream_time(self) -> float:
        return self.now() - self._stream_origin

    def _data_report(self, timeout_ms: int):
        if not self._started or not self.reporting:
            self._idle(timeout_ms)
            return None
        if not self._wait(self._stream_origin + self._next / self.stream.rate, timeout_ms):
            return None
        buttons, raw = self._sample(self._next)
        changed = buttons != self._last_buttons
        if not self.continuous and not changed:
            self._idle(timeout_ms)
            return None
        self._next += 1
        if not self.realtime:
            self._clock = max(self._clock, self._stream_origin + self._next / self.stream.rate)
        self._last_buttons = buttons
        if self._kernel_countdown is not None:
            self._kernel_countdown -= 1
            if self._kernel_countdown <= 0:
                self._kernel_countdown = None
                self.mode, self.continuous = p.IN_BUTTONS, False
                self.mode_history.append((self.mode, self.continuous))
        if self.mode == p.IN_BUTTONS_ACCEL:
            return p.encode_accel_report(buttons, raw)
        return p.encode_buttons_report(buttons)

    def disconnect(self):
        self.connected = False


class FakeDevice:
    """The object ``hidraw.device()`` returns, attached to a FakeRemote on open."""

    def __init__(self, backend: "FakeHidBackend"):
        self._backend = backend
        self._remote: FakeRemote | None = None
        self._error = ""
        self.nonblocking = False

    def _need(self) -> FakeRemote:
        if self._remote is None:
            raise ValueError("not open")
        return self._remote

    def open_path(self, path):
        path = bytes(path)
        for remote in self._backend.remotes:
            if remote.path == path:
                if remote.faults.permission_denied:
                    self._error = PERMISSION_MESSAGE.format(path=path.decode())
                    raise OSError(f"open failed ({path!r}): {self._error}")
                remote.opened += 1
                self._remote = remote
                self._error = ""
                return
        self._error = f"Failed to open a device with path '{path.decode()}': No such file"
        raise OSError(f"open failed ({path!r}): {self._error}")

    def open(self, vendor_id=0, product_id=0, serial_number=None):
        for info in self._backend.enumerate(vendor_id, product_id):
            if serial_number in (None, info["serial_number"]):
                return self.open_path(info["path"])
        raise OSError("open failed")

    def close(self):
        self._remote = None

    def set_nonblocking(self, value) -> int:
        self.nonblocking = bool(value)
        return 0

    def write(self, data) -> int:
        result = self._need().write(data)
        self._error = "" if result >= 0 else "write: Broken pipe"
        return result

    def read(self, max_length, timeout_ms=0):
        remote = self._need()
        try:
            return remote.read(max_length, 0 if self.nonblocking else timeout_ms)
        except OSError:
            self._error = "read error"
            raise

    def error(self) -> str:
        return self._error

    def get_product_string(self):
        return self._need().product_string

    def get_manufacturer_string(self):
        return "Nintendo"

    def get_serial_number_string(self):
        return self._need().serial


class FakeHidBackend:
    """Stands for the ``hidraw`` (or ``hid``) module: ``enumerate`` and ``device``.

    ``others`` are extra enumeration entries (dicts) for devices that are not
    Wii Remotes, such as a Wii U Pro controller or a keyboard.
    """

    __name__ = "fake-hidraw"

    def __init__(self, remotes=(), others=()):
        self.remotes = list(remotes)
        self.others = list(others)

    def _entry(self, remote: FakeRemote) -> dict:
        return {"path": remote.path, "vendor_id": p.VENDOR_ID, "product_id": remote.product_id,
                "serial_number": remote.serial, "release_number": 0x0100,
                "manufacturer_string": "Nintendo", "product_string": remote.product_string,
                "usage_page": 0x01, "usage": 0x05, "interface_number": -1, "bus_type": 2}

    def enumerate(self, vendor_id=0, product_id=0):
        entries = [self._entry(remote) for remote in self.remotes] + list(self.others)
        return [dict(entry) for entry in entries
                if vendor_id in (0, entry["vendor_id"]) and product_id in (0, entry["product_id"])]

    def device(self) -> FakeDevice:
        return FakeDevice(self)


def wii_u_pro_entry(path=b"/dev/hidraw9") -> dict:
    """What a Wii U Pro controller looks like in enumeration (same ids as a -TR remote)."""
    return {"path": path, "vendor_id": p.VENDOR_ID, "product_id": 0x0330,
            "serial_number": "", "release_number": 0, "manufacturer_string": "Nintendo",
            "product_string": "Nintendo RVL-CNT-01-UC", "usage_page": 1, "usage": 5,
            "interface_number": -1, "bus_type": 2}


class FakeJoyCon:
    """A Joy-Con (or Pro Controller) in software, for ``workbench.capture.joycon``.

    Answers every 0x01 subcommand with a 0x21 reply (IMU on/off 0x40, report
    mode 0x03, player lights 0x30, anything else acknowledged), and once the
    full mode 0x30 is selected sends a 0x30 report every 15 ms carrying three
    IMU samples 5 ms apart from ``accel`` (n, 3) int16 counts (1/4096 g), the IMU
    bytes zero while the IMU is off. ``buttons`` (n,) are Wii-style masks, sent
    as the Joy-Con's bytes (B is ZL on a left Joy-Con). Faults used:
    write_failures, writes_always_fail, disconnect_at (a sample index),
    permission_denied. Time as FakeRemote (virtual unless ``realtime``).
    """

    report_period = 0.015

    def __init__(self, accel, buttons=None, *, product_id: int = 0x2007,
                 product_string: str | None = None, path: bytes = b"/dev/hidraw4",
                 serial: str = "98:b6:e9:00:00:01", faults: Faults | None = None,
                 realtime: bool = False):
        from workbench.capture import joycon

        self._joycon = joycon
        self.accel = np.asarray(accel, dtype=np.int64).reshape(-1, 3)
        self.buttons_stream = (np.zeros(self.accel.shape[0], dtype=np.int64) if buttons is None
                               else np.asarray(buttons, dtype=np.int64).reshape(-1))
        self.product_id = product_id
        self.product_string = product_string or joycon.PRODUCTS[product_id]
        self.path = path
        self.serial = serial
        self.faults = faults or Faults()
        self.realtime = realtime
        self.imu = False
        self.mode = joycon.IN_SIMPLE
        self.lights = 0
        self.connected = True
        self.opened = 0
        self.written: list[bytes] = []
        self.subcommands: list[tuple] = []
        self.writes_refused = 0
        self._writes = 0
        self._pending: deque = deque()
        self._next = 0
        self._clock = 0.0
        self._t0 = None
        self._timer = 0

    def now(self) -> float:
        if self.realtime:
            return 0.0 if self._t0 is None else time.monotonic() - self._t0
        return self._clock

    def _button_bytes(self, index: int) -> bytes:
        mask = int(self.buttons_stream[min(index, self.buttons_stream.shape[0] - 1)]) \
            if index < self.buttons_stream.shape[0] else 0
        return self._joycon.encode_buttons(mask, self.product_id)

    def write(self, data) -> int:
        data = bytes(data)
        if not _accept_write(self, data):
            return -1
        jc = self._joycon
        if len(data) >= 11 and data[0] == jc.OUTPUT_SUBCOMMAND:
            command, args = data[10], data[11:]
            self.subcommands.append((command, args[:1]))
            if command == jc.SUB_IMU:
                self.imu = bool(args[0])
            elif command == jc.SUB_REPORT_MODE:
                self.mode = args[0]
            elif command == jc.SUB_PLAYER_LIGHTS:
                self.lights = args[0]
            self._pending.append(jc.encode_subcommand_reply(self._timer, self._button_bytes(
                self._next), command))
        return len(data)

    def read(self, max_length: int, timeout_ms: int) -> list:
        if not self.connected:
            raise OSError("read error")
        if self._t0 is None:
            self._t0 = time.monotonic()
        if self.faults.disconnect_at is not None and self._next >= self.faults.disconnect_at:
            self.connected = False
            raise OSError("read error")
        if self._pending:
            return list(self._pending.popleft()[:max_length])
        jc = self._joycon
        if self.mode != jc.IN_FULL:
            if self.realtime:
                time.sleep(max(timeout_ms, 1) / 1000.0)
            else:
                self._clock += max(timeout_ms, 1) / 1000.0
            return []
        due = (self._next // jc.SAMPLES_PER_REPORT + 1) * self.report_period
        if self.realtime:
            remaining = due - self.now()
            if remaining > timeout_ms / 1000.0:
                time.sleep(max(timeout_ms, 0) / 1000.0)
                return []
            if remaining > 0:
                time.sleep(remaining)
        else:
            self._clock = max(self._clock, due)
        indices = range(self._next, self._next + jc.SAMPLES_PER_REPORT)
        last = self.accel.shape[0] - 1
        samples = [self.accel[min(i, last)] if self.imu else (0, 0, 0) for i in indices]
        self._timer = (self._timer + 1) & 0xFF
        report = jc.encode_full_report(self._timer, self._button_bytes(indices[-1]), samples)
        self._next += jc.SAMPLES_PER_REPORT
        return list(report[:max_length])
