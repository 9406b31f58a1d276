"""The Wii Remote driver, over hidapi (paper section 4: the user's "order").

Finds remotes (vendor 0x057E, products 0x0306 and 0x0330, not the Wii U Pro
controller that shares 0x0330), opens them with hidapi's ``hidraw`` module on
Linux (Bluetooth and USB) and its ``hid`` module elsewhere, reads and checks the
accelerometer calibration from EEPROM 0x16 (then the copy at 0x20, then
documented defaults, saying which was used), selects continuous report 0x31,
decodes the 10-bit axes to g and the buttons, and lights LEDs while recording.
``ButtonRecorder`` records an order delimited by B (press starts, release ends)
in a background thread with a live queue and callback.

It survives what real remotes and hosts do: unsolicited status reports (the
remote then stops sending data until the mode is set again, so the mode is
re-sent), read replies nobody here asked for (ignored), ``write`` returning -1
(retried, then a clear error), a remote that goes silent or falls back to
buttons-only reports because Linux's hid-wiimote driver set its own mode (the
mode is re-sent), and a disconnect in the middle of a recording
(``RemoteDisconnected`` carries the samples recorded so far). A permission error
on /dev/hidraw* says which udev rule fixes it.

The protocol itself is in ``workbench.capture.protocol``; why this is written
here rather than taken from a library: docs/design.md. Nothing here was tried
on a real remote; the tests drive it through ``workbench.capture.fakeremote``.
"""

from __future__ import annotations

import os
import queue
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from importlib import import_module

import numpy as np

from workbench.capture import protocol as p
from workbench.capture.recording import BUTTON_B, BUTTON_NAMES, Recording

UDEV_RULE_FILE = "/etc/udev/rules.d/70-wiimote.rules"
UDEV_RULE = (
    '# Nintendo Wii Remote (RVL-CNT-01 and -TR), USB and Bluetooth\n'
    'KERNEL=="hidraw*", KERNELS=="*057E:0306*", MODE="0660", TAG+="uaccess"\n'
    'KERNEL=="hidraw*", KERNELS=="*057E:0330*", MODE="0660", TAG+="uaccess"\n'
)
NOMINAL_RATE = 100.0
READ_SIZE = 32
# Re-send the mode when no 0x31 report came for this long (5 report periods).
SILENCE_S = 0.05


class WiimoteError(OSError):
    """Something went wrong talking to a Wii Remote; the message says what to do."""


class RemoteDisconnected(WiimoteError):
    """The remote went away. ``recording`` holds what was recorded until then (or None)."""

    def __init__(self, message: str, recording: Recording | None = None):
        super().__init__(message)
        self.recording = recording


class WriteRefused(WiimoteError):
    """``write`` kept returning -1."""


@dataclass(frozen=True)
class RemoteInfo:
    """One Wii Remote found by enumeration."""

    path: bytes
    product_id: int
    product_string: str
    serial_number: str = ""
    bus_type: int | None = None


@dataclass(frozen=True)
class Sample:
    """One accelerometer report: t seconds (the driver's clock), accel (3,) g,
    buttons mask, raw (3,) counts."""

    t: float
    accel: tuple
    buttons: int
    raw: tuple


def hid_backend(platform: str | None = None):
    """hidapi's module for this system: ``hidraw`` on Linux (it sees Bluetooth
    remotes; ``hid`` is libusb-only there), else ``hid``."""
    platform = sys.platform if platform is None else platform
    names = ("hidraw", "hid") if platform.startswith("linux") else ("hid",)
    for name in names:
        try:
            module = import_module(name)
        except ImportError:
            continue
        if hasattr(module, "device") and hasattr(module, "enumerate"):
            return module
    raise WiimoteError("the hidapi package is not installed (pip install hidapi); note that "
                       "the different PyPI package also called 'hid' does not work here")


def is_wii_remote(entry: dict) -> bool:
    return (entry.get("vendor_id") == p.VENDOR_ID and entry.get("product_id") in p.PRODUCT_IDS
            and p.WII_U_PRO_MARKER not in (entry.get("product_string") or ""))


def find_remotes(backend=None) -> list[RemoteInfo]:
    """Every Wii Remote hidapi can see (empty when none)."""
    backend = hid_backend() if backend is None else backend
    found, seen = [], set()
    for product_id in p.PRODUCT_IDS:
        for entry in backend.enumerate(p.VENDOR_ID, product_id):
            path = entry.get("path")
            if not is_wii_remote(entry) or path in seen:
                continue
            seen.add(path)
            found.append(RemoteInfo(path, entry["product_id"], entry.get("product_string") or "",
                                    entry.get("serial_number") or "", entry.get("bus_type")))
    return found


def permission_help(path, rule: str = UDEV_RULE, rule_file: str = UDEV_RULE_FILE,
                    what: str = "remote") -> str:
    shown = path.decode(errors="replace") if isinstance(path, bytes) else str(path)
    lines = "".join(f"    {line}\n" for line in rule.splitlines())
    return (f"permission denied opening {shown}: /dev/hidraw* is root-only by default. "
            f"Allow your user with a udev rule: write\n{lines}to {rule_file}, run "
            f"'sudo udevadm control --reload-rules && sudo udevadm trigger', and reconnect the "
            f"{what} (for a quick test only: sudo chmod a+rw {shown})")


def open_hid_path(backend, path: bytes, what: str, rule: str = UDEV_RULE,
                  rule_file: str = UDEV_RULE_FILE):
    """``backend.device()`` opened at ``path``; a permission problem says which
    udev rule fixes it, any other failure names the path and hidapi's reason."""
    device = backend.device()
    try:
        device.open_path(path)
    except OSError as error:
        detail = f"{error} {_device_error(device)}"
        denied = "permission denied" in detail.lower() or isinstance(error, PermissionError)
        local = path.decode(errors="replace")
        if not denied and local.startswith("/dev/") and os.path.exists(local):
            denied = not os.access(local, os.R_OK | os.W_OK)
        if denied:
            raise PermissionError(permission_help(path, rule, rule_file, what)) from None
        raise WiimoteError(f"cannot open the {what} at {local}: {detail.strip()}") from None
    return device


class HidController:
    """What every handheld controller over hidapi shares: output reports with
    retries when ``write`` returns -1, reads that turn a disconnect into
    RemoteDisconnected, best-effort writes while streaming, and the counters.

    Parameters
    ----------
    device : an open hidapi device (``hidraw.device()`` after ``open_path``) or
        anything with its ``read``/``write``/``close``/``error`` surface
    info : RemoteInfo, for names in messages and recordings
    clock : seconds, monotonic; sample times come from it
    sleep : how to wait between write retries
    """

    default_name = "controller"
    default_product = 0
    what = "controller"
    not_found = "no controller found"
    udev_rule, udev_rule_file = UDEV_RULE, UDEV_RULE_FILE
    read_size = READ_SIZE

    def __init__(self, device, info: RemoteInfo | None = None, *, clock=time.monotonic,
                 sleep=time.sleep, read_timeout_ms: int = 20, reply_timeout_s: float = 1.0,
                 write_retries: int = 5):
        self.device = device
        self.info = info or RemoteInfo(b"", self.default_product, self.default_name)
        self.clock = clock
        self.sleep = sleep
        self.read_timeout_ms = int(read_timeout_ms)
        self.reply_timeout_s = float(reply_timeout_s)
        self.write_retries = int(write_retries)
        self.leds = 0
        self.buttons = 0
        self.calibration = p.DEFAULT_CALIBRATION
        self.calibration_problems: list[str] = []
        self.stats = {"reports": 0, "samples": 0, "mode_sends": 0, "silences": 0,
                      "other_reports": 0, "write_retries": 0, "write_failures": 0}
        self._last_t = -np.inf
        self._last_data = None     # clock of the last data report
        self._last_mode = -1e9     # clock of the last reporting-mode request

    @property
    def name(self) -> str:
        return self.info.product_string or self.default_name

    @classmethod
    def find(cls, backend) -> list[RemoteInfo]:
        """The controllers of this kind that ``backend`` enumerates."""
        raise NotImplementedError

    @classmethod
    def open(cls, path=None, *, backend=None, initialise: bool = True, **options):
        """Open the controller at ``path`` (bytes or str), or the first one found,
        and (with ``initialise``) set it up for streaming."""
        backend = hid_backend() if backend is None else backend
        found = cls.find(backend)
        if path is None:
            if not found:
                raise WiimoteError(cls.not_found)
            info = found[0]
        else:
            path = path.encode() if isinstance(path, str) else bytes(path)
            info = next((r for r in found if r.path == path),
                        RemoteInfo(path, cls.default_product, cls.default_name))
        device = open_hid_path(backend, info.path, cls.what, cls.udev_rule, cls.udev_rule_file)
        controller = cls(device, info, **options)
        if initialise:
            try:
                controller.initialise()
            except BaseException:
                controller.close()
                raise
        return controller

    def initialise(self):
        self._initialize_device()

    def close(self):
        try:
            self.device.close()
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _prepare(self, report: bytes) -> bytes:
        """Hook: the bytes actually sent for ``report``."""
        return bytes(report)

    def write(self, report: bytes):
        """Send one output report; retry when write returns -1, then WriteRefused."""
        report = self._prepare(report)
        for attempt in range(self.write_retries):
            result = self.device.write(report)
            if result is not None and result >= 0:
                return
            self.stats["write_retries"] += 1
            self.sleep(0.002 * (attempt + 1))
        self.stats["write_failures"] += 1
        reason = _device_error(self.device)
        raise WriteRefused(f"the {self.name} refused report 0x{report[0]:02x} "
                           f"{self.write_retries} times (write returned -1"
                           f"{': ' + reason if reason else ''}); is it still connected?")

    def _try(self, action, *args) -> bool:
        """Best effort while streaming: a refused write is counted, not fatal
        (a dead controller shows up as a read error right after)."""
        try:
            action(*args)
            return True
        except WiimoteError:
            return False

    def read_report(self, timeout_ms: int | None = None) -> list:
        timeout_ms = self.read_timeout_ms if timeout_ms is None else timeout_ms
        try:
            return list(self.device.read(self.read_size, timeout_ms))
        except (OSError, ValueError) as error:
            reason = _device_error(self.device)
            raise RemoteDisconnected(f"the {self.name} disconnected ({error}"
                                     f"{'; ' + reason if reason else ''})") from None

    def _timestamp(self) -> float:
        """The clock now, kept strictly increasing from sample to sample."""
        now = float(self.clock())
        if now <= self._last_t:
            now = self._last_t + 1e-6
        self._last_t = now
        return now

    def _initialize_device(self):
        set_nonblocking = getattr(self.device, "set_nonblocking", None)
        if set_nonblocking is not None:
            set_nonblocking(0)


class Wiimote(HidController):
    """One open Wii Remote (see HidController for the parameters).

    Attributes
    ----------
    calibration : protocol.Calibration (``origin`` says which copy, or "defaults")
    calibration_problems : list of str, why a copy was not used
    stats : dict of counters (status reports, mode re-sends, foreign replies, ...)
    """

    default_name = "Nintendo RVL-CNT-01"
    default_product = 0x0306
    what = "Wii Remote"
    not_found = ("no Wii Remote found: pair it over Bluetooth (press 1+2 or the red sync "
                 "button; on Linux 'bluetoothctl', then 'scan on' and 'connect ADDRESS'), or "
                 "use --source replay FILE / --source simulated GESTURE")

    def __init__(self, device, info: RemoteInfo | None = None, **options):
        super().__init__(device, info, **options)
        self.rumble = False
        self.stats.update({"status_reports": 0, "foreign_replies": 0, "acks": 0,
                           "ack_errors": 0, "buttons_only": 0})

    @classmethod
    def find(cls, backend) -> list[RemoteInfo]:
        return find_remotes(backend)

    def initialise(self):
        """Blocking reads, calibration, LED 1, continuous 0x31 reports."""
        self._initialize_device()
        self.read_calibration()
        self.set_leds(p.LED_1)
        self.set_mode()

    def _prepare(self, report: bytes) -> bytes:
        report = bytearray(report)       # bit 0 of byte 1 is rumble in every output report
        if len(report) > 1:
            report[1] = (report[1] & 0xFE) | int(self.rumble)
        return bytes(report)

    def set_mode(self):
        self.write(p.mode_report(p.IN_BUTTONS_ACCEL, continuous=True))
        self.stats["mode_sends"] += 1
        self._last_mode = self.clock()

    def set_leds(self, leds: int):
        self.write(p.leds_report(leds))
        self.leds = leds

    def read_memory(self, address: int, size: int, space: int = p.SPACE_EEPROM) -> bytes:
        """Read ``size`` bytes of EEPROM (or registers); other reports arriving
        meanwhile are handled as in ``poll``. Raises WiimoteError on a read error
        or when no reply comes within ``reply_timeout_s``."""
        self.write(p.read_request(address, size, space))
        data = bytearray()
        deadline = self.clock() + self.reply_timeout_s
        while len(data) < size:
            if self.clock() > deadline:
                raise WiimoteError(f"no reply to the read of {size} bytes at 0x{address:04x}")
            report = self.read_report()
            if not report:
                continue
            if report[0] == p.IN_READ_REPLY and len(report) >= 6:
                where, chunk_size, error, chunk = p.decode_read_reply(report)
                expected = (address + len(data)) & 0xFFFF
                if where != expected:
                    self.stats["foreign_replies"] += 1     # someone else's read
                    continue
                if error:
                    raise WiimoteError(f"read of 0x{address:04x} failed with error {error}")
                data += chunk[:size - len(data)]
                continue
            self._handle(report)
        return bytes(data)

    def read_calibration(self) -> p.Calibration:
        """EEPROM 0x16, else the backup at 0x20, else DEFAULT_CALIBRATION."""
        self.calibration_problems = []
        for address, origin in ((p.CALIBRATION_ADDRESS, "eeprom-0x16"),
                                (p.CALIBRATION_BACKUP_ADDRESS, "eeprom-0x20")):
            try:
                block = self.read_memory(address, p.CALIBRATION_SIZE)
                self.calibration = p.decode_calibration(block, origin)
                return self.calibration
            except (WiimoteError, ValueError) as error:
                if isinstance(error, (RemoteDisconnected, WriteRefused)):
                    raise
                self.calibration_problems.append(f"{origin}: {error}")
        self.calibration = p.DEFAULT_CALIBRATION
        return self.calibration

    def _resend_mode(self, always: bool = False):
        if always or self.clock() - self._last_mode >= SILENCE_S:
            self._try(self.set_mode)

    def _handle(self, report) -> Sample | None:
        """Act on one input report; a Sample for 0x31."""
        kind = report[0]
        self.stats["reports"] += 1
        if kind == p.IN_BUTTONS_ACCEL and len(report) >= 6:
            buttons, raw = p.decode_accel_report(report)
            self.buttons = buttons
            now = self._timestamp()
            self._last_data = now
            self.stats["samples"] += 1
            accel = tuple(float(v) for v in self.calibration.counts_to_g(raw))
            return Sample(now, accel, buttons, raw)
        if len(report) >= 3:
            self.buttons = p.decode_buttons(report[1], report[2])
        if kind == p.IN_STATUS:
            # Sent on request, and unasked when an extension comes or goes: data
            # reports stop until the mode is set again (hid-wiimote also sets its own).
            self.stats["status_reports"] += 1
            self._resend_mode(always=True)
        elif kind == p.IN_READ_REPLY:
            self.stats["foreign_replies"] += 1
        elif kind == p.IN_ACK:
            self.stats["acks"] += 1
            if len(report) >= 5 and report[4]:
                self.stats["ack_errors"] += 1
        elif kind == p.IN_BUTTONS:
            self.stats["buttons_only"] += 1     # someone (hid-wiimote) changed the mode
            self._resend_mode()
        else:
            self.stats["other_reports"] += 1
            self._resend_mode()
        return None

    def poll(self, timeout_ms: int | None = None) -> Sample | None:
        """Read one report and act on it; the Sample when it was accelerometer data."""
        report = self.read_report(timeout_ms)
        if not report:
            now = self.clock()
            if self._last_data is None or now - self._last_data >= SILENCE_S:
                self.stats["silences"] += 1
                self._resend_mode()
            return None
        return self._handle(report)


def _device_error(device) -> str:
    try:
        return str(device.error() or "")
    except (AttributeError, OSError, ValueError):
        return ""


@dataclass
class _Order:
    kept: deque
    state: str = "waiting"       # waiting -> recording -> finishing -> done
    after_release: int = 0
    extra: list = field(default_factory=list)


class OrderThread:
    """``wait`` / ``stop`` of a recorder whose thread sets ``_done`` when the order
    is over, with ``_result`` (a Recording or None) and ``_error`` (raised again
    here, in the caller's thread; a RemoteDisconnected carries ``_result``)."""

    waiting_hint = "hold B while moving, then release it"

    def wait(self, timeout: float | None = None) -> Recording:
        """Block until the order is over; the Recording."""
        if not self._done.wait(timeout):
            raise TimeoutError(f"no complete order within {timeout} s ({self.waiting_hint})")
        return self._finish()

    def stop(self) -> Recording:
        """End now; the Recording so far (the button may still be held)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        return self._finish()

    def _nothing_recorded(self) -> str:
        return "nothing recorded"

    def _finish(self) -> Recording:
        if self._error is not None:
            if isinstance(self._error, RemoteDisconnected):
                raise RemoteDisconnected(str(self._error), self._result) from self._error
            raise self._error
        if self._result is None:
            raise ValueError(self._nothing_recorded())
        return self._result


class ButtonRecorder(OrderThread):
    """Record one order from a remote: from B's press to its release, in a thread.

    The samples from ``pre_roll_s`` before the press and ``post_roll_s`` after the
    release are kept too (the measurement reads gravity there); the buttons
    column shows where B was held. Every sample is put on ``samples`` (a
    queue.Queue) and given to ``on_sample`` as it arrives, so a UI can plot the
    stream live. LEDs: 1 while armed, all four while B is held.

    ``start()`` then ``wait()`` (or ``record()``) returns the Recording;
    ``stop()`` ends early and returns what there is. A disconnect raises
    RemoteDisconnected from ``wait``/``stop`` with ``.recording`` set to the
    samples kept so far.
    """

    def __init__(self, remote: Wiimote, *, on_sample=None, label: str | None = None,
                 button: int = BUTTON_B, pre_roll_s: float = 0.5, post_roll_s: float = 0.4,
                 max_wait_s: float | None = None, max_order_s: float = 60.0,
                 source: str = "wiimote", device: str | None = None, metadata=None,
                 rate: float = NOMINAL_RATE):
        self.remote = remote
        self.on_sample = on_sample
        self.label = label
        self.button = int(button)
        self.pre_roll = max(0, int(round(pre_roll_s * rate)))
        self.post_roll = max(1, int(round(post_roll_s * rate)))
        self.max_wait_s = max_wait_s
        self.max_order = int(round(max_order_s * rate))
        self.source = source
        self.device = device or remote.name
        self.metadata = dict(metadata or {})
        self.samples: queue.Queue = queue.Queue()
        self._order = _Order(deque(maxlen=self.pre_roll + 1))
        self._stop = threading.Event()
        self._done = threading.Event()
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._result: Recording | None = None

    @property
    def state(self) -> str:
        return self._order.state

    @property
    def button_name(self) -> str:
        return BUTTON_NAMES.get(self.button, f"button 0x{self.button:04x}")

    def start(self) -> "ButtonRecorder":
        if self._thread is not None:
            raise RuntimeError("this recorder was already started")
        self._thread = threading.Thread(target=self._run, name="wiimote-recorder", daemon=True)
        self._thread.start()
        return self

    def record(self, timeout: float | None = None) -> Recording:
        """``start()`` then ``wait(timeout)``. When the time runs out, the thread is
        stopped before the TimeoutError goes up: nothing is left reading the remote
        (and queueing its samples without end) behind the caller's back."""
        self.start()
        try:
            return self.wait(timeout)
        except TimeoutError:
            self._stop.set()
            self._thread.join()
            raise

    def _nothing_recorded(self) -> str:
        return f"nothing recorded: {self.button_name} was never pressed"

    def _run(self):
        order, remote = self._order, self.remote
        started = remote.clock()
        try:
            remote._try(remote.set_leds, p.LED_1)
            while not self._stop.is_set() and order.state != "done":
                sample = remote.poll()
                if (order.state == "waiting" and self.max_wait_s is not None
                        and remote.clock() - started > self.max_wait_s):
                    raise TimeoutError(f"{self.button_name} was not pressed within "
                                       f"{self.max_wait_s} s")
                if sample is None:
                    continue
                self.samples.put(sample)
                if self.on_sample is not None:
                    self.on_sample(sample)
                self._step(sample)
        except BaseException as error:   # handed to wait()/stop() in the caller's thread
            self._error = error
        finally:
            self._result = self._build()
            remote._try(remote.set_leds, p.LED_1)
            self._done.set()

    def _step(self, sample: Sample):
        order, held = self._order, bool(sample.buttons & self.button)
        if order.state == "waiting":
            order.kept.append(sample)
            if held:
                order.state = "recording"
                order.kept = deque(order.kept)          # no longer a ring
                self.remote._try(self.remote.set_leds, p.LED_1 | p.LED_2 | p.LED_3 | p.LED_4)
            return
        order.kept.append(sample)
        if held:
            order.state, order.after_release = "recording", 0   # pressed again: same order
        else:
            if order.state == "recording":
                self.remote._try(self.remote.set_leds, p.LED_1)
            order.state = "finishing"
            order.after_release += 1
            if order.after_release >= self.post_roll:
                order.state = "done"
        if len(order.kept) >= self.max_order + self.pre_roll + self.post_roll:
            order.state = "done"

    def _build(self) -> Recording | None:
        order = self._order
        if order.state == "waiting" or not order.kept:
            return None
        kept = list(order.kept)
        t = np.array([s.t for s in kept]) - kept[0].t
        rate = NOMINAL_RATE
        if len(kept) > 10 and t[-1] > 0:
            rate = round((len(kept) - 1) / t[-1], 2)
        remote = self.remote
        metadata = dict(self.metadata, stats=dict(remote.stats),
                        complete=order.state == "done")
        if remote.calibration_problems:
            metadata["calibration_problems"] = list(remote.calibration_problems)
        if self._error is not None:
            metadata["error"] = str(self._error)
        return Recording(t=t, accel=np.array([s.accel for s in kept]),
                         buttons=np.array([s.buttons for s in kept], dtype=np.int64),
                         label=self.label, source=self.source, device=self.device,
                         calibration=remote.calibration.to_json(), rate=rate, metadata=metadata)

