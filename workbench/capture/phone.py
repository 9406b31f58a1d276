"""A phone as the remote: its accelerometer, streamed from a web page over the local network.

Every phone has an accelerometer and a browser, and the browser gives the
accelerometer to a page (the ``devicemotion`` event's
``accelerationIncludingGravity``, in m/s^2) when the page comes over HTTPS.
``PhoneServer`` is a small HTTPS and WebSocket endpoint, started only when
asked and bound to one address (the computer's address on the local network,
or 127.0.0.1), that serves exactly two things under a fresh random token:

- ``https://ADDRESS:PORT/TOKEN``: the phone page (``phone_page.html``), one
  large "hold to record" button;
- ``wss://ADDRESS:PORT/TOKEN/ws``: the sensor stream the page sends.

Every other request, and every request with a missing or wrong token, gets
403; nothing of the file system is served. The certificate is self-signed,
made with ``openssl`` on first use and kept in the user's data folder (the
key readable by its owner only); the page says how to accept it.

Messages (JSON text frames, at most MAX_MESSAGE_BYTES) are checked by
``parse_message`` before anything is kept; samples go to a bounded buffer
(MAX_BUFFERED_SAMPLES, the oldest dropped first) and a recording holds at most
MAX_RECORDING_SAMPLES of them, so a hostile client can neither crash the
kernel nor fill its memory. A client that sends something malformed is told
why and disconnected.

The page streams while it is open (so the live plot moves and the rest before
and after the gesture is recorded, which the measurement needs for gravity)
and marks the samples taken while the button is held; ``PhoneRecorder`` keeps
the order as ``ButtonRecorder`` does for a Wii Remote: from PRE_ROLL_S before
the press to POST_ROLL_S after the release, B's bit set where the button was
held.

The phone's frame
-----------------
The browser's device frame (W3C DeviceOrientation Event spec): x to the right
of the screen, y up along the screen towards the top edge, z out of the
screen; at rest lying flat, screen up, it reads (0, 0, +9.81) m/s^2. Held the
way the workbench asks, **flat in the palm, screen up, its top edge pointing
away from you** (the way a Wii Remote is held, pointing forward, buttons up),
that frame is the remote's (x right, y towards the tip, z out of the button
face; flat at rest +1 g on z): ``PHONE_TO_REMOTE`` is the identity, and the
conversion is a division by the standard gravity 9.80665 m/s^2.

Timing: phones deliver 50 to 100 samples per second, unevenly.
``phone_recording`` resamples them (linear interpolation) to RATE, the rate
of the Wii Remote's recordings, and keeps the original sample times in the
metadata (``phone.original_t_s``).
"""

from __future__ import annotations

import asyncio
import atexit
import ipaddress
import json
import math
import os
import secrets
import shutil
import socket
import subprocess
import tempfile
import threading
import weakref
from collections import deque
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import numpy as np

from workbench import storage
from workbench.capture.recording import BUTTON_B, Recording
from workbench.capture.wiimote import OrderThread

__all__ = [
    "STANDARD_GRAVITY", "PHONE_TO_REMOTE", "RATE", "MAX_MESSAGE_BYTES", "MAX_SAMPLES_PER_MESSAGE",
    "MAX_BUFFERED_SAMPLES", "MAX_RECORDING_SAMPLES", "MAX_ACCEL_MS2", "HOLDING",
    "PhoneMessageError", "PhoneSample", "parse_message", "phone_recording", "lan_address",
    "ensure_certificate", "certificate_dir", "PhoneServer", "PhoneRecorder",
]

STANDARD_GRAVITY = 9.80665
# Phone (W3C device frame) -> remote frame, for the phone held as HOLDING says.
PHONE_TO_REMOTE = np.eye(3)
HOLDING = ("flat in the palm, screen up, its top edge pointing away from you "
           "(as a Wii Remote is held: pointing forward, buttons up)")
# The recording format's rate: that of the Wii Remote's recordings.
RATE = 100.0
PRE_ROLL_S = 0.5
POST_ROLL_S = 0.4
# One message carries what the page gathered in about a tenth of a second (at
# most 10 samples at 100 Hz): 64 samples of five short numbers fit in 4 KiB.
MAX_SAMPLES_PER_MESSAGE = 64
MAX_MESSAGE_BYTES = 16 * 1024
# What the kernel holds for a recorder that has not read it yet: 20 s at 100 Hz.
MAX_BUFFERED_SAMPLES = 2000
# A phone recording: at most 30 s at 100 Hz (the original times go in the header).
MAX_RECORDING_SAMPLES = 3000
MAX_DEVICE_CHARS = 100
# Phones measure up to about 8 g (some 16 g); anything far beyond is not a hand.
MAX_ACCEL_MS2 = 64 * STANDARD_GRAVITY
# Event timestamps are milliseconds since the page loaded: a day bounds them.
MAX_TIMESTAMP_MS = 86_400_000.0
MAX_CONNECTIONS = 4
CERTIFICATE_NAME = "phone-certificate.pem"
KEY_NAME = "phone-key.pem"
CERTIFICATE_DAYS = 397
PAGE_FILE = "phone_page.html"
ADDRESS_ENV = "WORKBENCH_PHONE_ADDRESS"


class PhoneMessageError(ValueError):
    """A message from the phone page that is refused; says what is wrong."""


@dataclass(frozen=True)
class PhoneSample:
    """One devicemotion event: t seconds (the page's clock), accel (3,) m/s^2 in
    the phone's frame, held (the page's button down)."""

    t: float
    accel: tuple
    held: bool


@dataclass(frozen=True)
class PhoneMessage:
    kind: str                    # "hello" or "samples"
    device: str = ""
    samples: tuple = ()


# ---------------------------------------------------------------------------
# Messages


def _number(value, where: str, limit: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PhoneMessageError(f"{where}: must be a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise PhoneMessageError(f"{where}: must be finite")
    if abs(value) > limit:
        raise PhoneMessageError(f"{where}: {value:g} is beyond {limit:g}")
    return value


def _device_name(value) -> str:
    if not isinstance(value, str):
        raise PhoneMessageError(f"hello: 'device' must be a string, got {type(value).__name__}")
    allowed = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 ;:._/,()+-")
    cleaned = "".join(c for c in value if c in allowed).strip()
    return " ".join(cleaned.split())[:MAX_DEVICE_CHARS]


def parse_message(data) -> PhoneMessage:
    """Check one message from the phone page; the PhoneMessage, or PhoneMessageError.

    ``{"type": "hello", "device": "..."}`` names the phone (kept as printable
    characters, at most MAX_DEVICE_CHARS); ``{"type": "samples", "samples":
    [[t_ms, ax, ay, az, held], ...]}`` carries 1 to MAX_SAMPLES_PER_MESSAGE
    events: t_ms the event's timestamp in milliseconds (0 to MAX_TIMESTAMP_MS),
    ax ay az in m/s^2 (within MAX_ACCEL_MS2), held 0 or 1. Refused: anything
    not text, longer than MAX_MESSAGE_BYTES, not JSON (NaN and Infinity
    included), nested deeper than needed, of another shape or type.
    """
    if isinstance(data, (bytes, bytearray, memoryview)):
        raise PhoneMessageError("binary messages are not accepted; send JSON text")
    if not isinstance(data, str):
        raise PhoneMessageError(f"a message must be text, got {type(data).__name__}")
    if len(data) > MAX_MESSAGE_BYTES or len(data.encode("utf-8", "surrogatepass")) > MAX_MESSAGE_BYTES:
        raise PhoneMessageError(f"message longer than {MAX_MESSAGE_BYTES} bytes")
    try:
        value = storage.load_json_text(data, max_depth=3)
    except ValueError as error:
        raise PhoneMessageError(f"not valid JSON ({getattr(error, 'msg', None) or error})") from None
    if not isinstance(value, dict):
        raise PhoneMessageError(f"a message must be a JSON object, got {type(value).__name__}")
    kind = value.get("type")
    if kind == "hello":
        return PhoneMessage("hello", device=_device_name(value.get("device", "")))
    if kind != "samples":
        raise PhoneMessageError(f"unknown message type {storage.excerpt(kind)}; "
                                "expected 'hello' or 'samples'")
    rows = value.get("samples")
    if not isinstance(rows, list) or not rows:
        raise PhoneMessageError("'samples' must be a non-empty list")
    if len(rows) > MAX_SAMPLES_PER_MESSAGE:
        raise PhoneMessageError(f"{len(rows)} samples in one message "
                                f"(at most {MAX_SAMPLES_PER_MESSAGE})")
    samples = []
    for index, row in enumerate(rows):
        where = f"samples[{index}]"
        if not isinstance(row, list) or len(row) != 5:
            raise PhoneMessageError(f"{where}: must be [t_ms, ax, ay, az, held]")
        t_ms = _number(row[0], f"{where} t_ms", MAX_TIMESTAMP_MS)
        if t_ms < 0:
            raise PhoneMessageError(f"{where} t_ms: must not be negative")
        accel = tuple(_number(row[axis], f"{where} {name}", MAX_ACCEL_MS2)
                      for axis, name in ((1, "ax"), (2, "ay"), (3, "az")))
        held = row[4]
        if isinstance(held, bool):
            held = int(held)
        if held not in (0, 1) or isinstance(held, float):
            raise PhoneMessageError(f"{where} held: must be 0 or 1, got {storage.excerpt(held)}")
        samples.append(PhoneSample(t_ms / 1000.0, accel, bool(held)))
    return PhoneMessage("samples", samples=tuple(samples))


# ---------------------------------------------------------------------------
# Recordings


def phone_recording(t, accel_ms2, held, *, rate: float = RATE, label: str | None = None,
                    device: str = "phone", metadata=None) -> Recording:
    """Phone samples -> a Recording in the remote's frame, in g, at ``rate``.

    Parameters
    ----------
    t : array, shape (n,)
        The events' times in seconds, strictly increasing, unevenly spaced.
    accel_ms2 : array, shape (n, 3)
        accelerationIncludingGravity in m/s^2, in the phone's frame.
    held : array, shape (n,)
        Whether the page's button was down at each event.

    The accelerations are turned into the remote's frame (``PHONE_TO_REMOTE``)
    and into g, then linearly interpolated at ``rate`` from the first event to
    the last; a resampled instant counts as held when the latest event before
    it was. The metadata keeps the original times (``phone.original_t_s``,
    from the first event, to 0.1 ms), their median rate and largest gap, and
    how the phone was held.
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    accel_ms2 = np.asarray(accel_ms2, dtype=np.float64)
    held = np.asarray(held, dtype=bool).reshape(-1)
    if accel_ms2.shape != (t.shape[0], 3) or held.shape != t.shape:
        raise ValueError(f"accel_ms2 must have shape (n, 3) and held (n,) with n = len(t) = "
                         f"{t.shape[0]}; got {accel_ms2.shape} and {held.shape}")
    if t.shape[0] < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("phone samples need at least two strictly increasing times")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(accel_ms2))):
        raise ValueError("phone samples hold non-finite values")
    relative = t - t[0]
    grid = np.arange(0.0, relative[-1] + 0.5 / rate, 1.0 / rate)
    grid = grid[grid <= relative[-1] + 1e-9]
    in_g = accel_ms2 @ PHONE_TO_REMOTE.T / STANDARD_GRAVITY
    resampled = np.column_stack([np.interp(grid, relative, in_g[:, axis]) for axis in range(3)])
    latest = np.searchsorted(relative, grid + 1e-9, side="right") - 1
    buttons = np.where(held[np.clip(latest, 0, None)], BUTTON_B, 0).astype(np.int64)
    steps = np.diff(relative)
    phone = {
        "holding": HOLDING,
        "axes": "phone x, y, z (W3C device frame) = remote x, y, z",
        "units": "accelerationIncludingGravity m/s^2 / 9.80665",
        "samples": int(t.shape[0]),
        "median_rate_hz": round(float(1.0 / np.median(steps)), 2),
        "largest_gap_s": round(float(steps.max()), 4),
        "original_t_s": np.round(relative, 4).tolist(),
    }
    return Recording(t=grid, accel=resampled, buttons=buttons, label=label, source="phone",
                     device=device, calibration=None, rate=float(rate),
                     metadata={**dict(metadata or {}), "phone": phone})


# ---------------------------------------------------------------------------
# Address and certificate


def lan_address() -> str:
    """This computer's address on the local network (the one its default route
    leaves from; no packet is sent), or 127.0.0.1 without a network."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("192.0.2.1", 9))   # TEST-NET-1: never routed anywhere
            address = probe.getsockname()[0]
        except OSError:
            return "127.0.0.1"
    return address if address and address != "0.0.0.0" else "127.0.0.1"


def certificate_dir() -> Path:
    """Where the phone page's certificate and key are kept: the user's data folder."""
    from workbench.resources import user_data_dir

    return user_data_dir() / "phone"


def _certificate_usable(certificate: Path) -> bool:
    """Whether ``certificate`` is still valid for a day (``openssl x509 -checkend``)."""
    openssl = shutil.which("openssl")
    if openssl is None:
        return True  # cannot check; the browser will say so when it has expired
    result = subprocess.run([openssl, "x509", "-checkend", "86400", "-noout", "-in", str(certificate)],
                            capture_output=True, timeout=30)
    return result.returncode == 0


def ensure_certificate(folder=None, addresses=()) -> tuple[Path, Path]:
    """The phone page's self-signed certificate and private key, made on first use.

    Kept in ``folder`` (default ``certificate_dir()``) as CERTIFICATE_NAME and
    KEY_NAME, written atomically, the key with mode 0600; made again when
    missing, unreadable or within a day of expiring. ``addresses`` (IP
    addresses) go into its subjectAltName with 127.0.0.1 and localhost. Made by
    the ``openssl`` command (a P-256 key, valid CERTIFICATE_DAYS days).
    """
    folder = Path(folder) if folder is not None else certificate_dir()
    certificate, key = folder / CERTIFICATE_NAME, folder / KEY_NAME
    if certificate.is_file() and key.is_file() and _certificate_usable(certificate):
        if hasattr(os, "chmod") and (key.stat().st_mode & 0o077):
            os.chmod(key, 0o600)
        return certificate, key
    openssl = shutil.which("openssl")
    if openssl is None:
        raise OSError("the phone page needs a certificate, made with the openssl command, which "
                      "is not installed (Debian/Ubuntu: apt install openssl; macOS has it)")
    names = ["DNS:localhost", "IP:127.0.0.1"]
    for address in addresses:
        ipaddress.ip_address(address)  # refuses anything that is not an address
        if f"IP:{address}" not in names:
            names.append(f"IP:{address}")
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".wb-cert-") as scratch:
        os.chmod(scratch, 0o700)
        scratch_key, scratch_certificate = Path(scratch) / "key.pem", Path(scratch) / "cert.pem"
        command = [openssl, "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                   "-nodes", "-days", str(CERTIFICATE_DAYS), "-subj", "/CN=cartoon-motion workbench phone page",
                   "-addext", "subjectAltName=" + ",".join(names),
                   "-keyout", str(scratch_key), "-out", str(scratch_certificate)]
        result = subprocess.run(command, capture_output=True, text=True, timeout=60)
        if result.returncode != 0:
            raise OSError(f"openssl could not make the phone page's certificate: "
                          f"{result.stderr.strip()[-300:]}")
        storage.atomic_write(key, scratch_key.read_bytes(), what="private key", mode=0o600)
        storage.atomic_write(certificate, scratch_certificate.read_bytes(), what="certificate")
    return certificate, key


# ---------------------------------------------------------------------------
# The server


def _page_template() -> str:
    return (files("workbench.capture") / PAGE_FILE).read_text(encoding="utf-8")


@dataclass
class ServerStats:
    refused_requests: int = 0
    refused_messages: int = 0
    dropped_samples: int = 0
    out_of_order_samples: int = 0
    connections: int = 0
    samples: int = 0
    last_error: str = ""

    def to_json(self) -> dict:
        return dict(self.__dict__)


_RUNNING: "weakref.WeakSet[PhoneServer]" = weakref.WeakSet()
SERVER_THREAD = "workbench-phone-server"


class _QuietHandshakes:
    """Drops tornado's log lines about refused TLS handshakes from the phone
    server's thread: a phone asking the user to accept the certificate refuses
    the first connections, which is expected, not an error worth a kernel message."""

    def filter(self, record) -> bool:
        return not (threading.current_thread().name == SERVER_THREAD
                    and "SSL Error" in str(record.msg))


@atexit.register
def _stop_all():  # the kernel shutting down, or the command ending
    for server in list(_RUNNING):
        server.stop()


class PhoneServer:
    """The HTTPS + WebSocket endpoint the phone page talks to (see the module docstring).

    host : the address to bind (default ``$WORKBENCH_PHONE_ADDRESS`` when set, else
        ``lan_address()``); port : 0 picks a free one.
    certificate_folder : where the certificate is kept (default the user's data folder).
    ``start()`` binds and serves in a thread of its own (its own asyncio loop, so
    a Jupyter kernel's loop is untouched); ``stop()`` closes every connection and
    the listening socket. Also a context manager. Samples arrive, oldest first,
    through ``next_sample(timeout)``.
    """

    def __init__(self, host: str | None = None, port: int = 0, *, certificate_folder=None):
        self.host = host or os.environ.get(ADDRESS_ENV, "").strip() or lan_address()
        ipaddress.ip_address(self.host)
        self.requested_port = int(port)
        self.port: int | None = None
        self.token = secrets.token_urlsafe(24)
        self.certificate_folder = certificate_folder
        self.stats = ServerStats()
        self.device = ""
        self._buffer: deque = deque()
        self._ready = threading.Condition()
        self._last_t = -math.inf
        self._sockets: set = set()
        self._listening = False
        self._loop = None
        self._thread = None
        self._http = None
        self._lock = threading.Lock()

    # -- public surface -------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._thread is not None

    @property
    def url(self) -> str:
        if self.port is None:
            raise RuntimeError("the phone server is not running")
        return f"https://{self.host}:{self.port}/{self.token}"

    @property
    def connected(self) -> int:
        return len(self._sockets)

    def start(self) -> "PhoneServer":
        with self._lock:
            if self._thread is not None:
                return self
            import ssl

            addresses = [] if self.host == "127.0.0.1" else [self.host]
            certificate, key = ensure_certificate(self.certificate_folder, addresses)
            context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
            context.minimum_version = ssl.TLSVersion.TLSv1_2
            context.load_cert_chain(str(certificate), str(key))
            started, failure = threading.Event(), []
            _quiet_handshakes()
            self._thread = threading.Thread(target=self._serve, args=(context, started, failure),
                                            name=SERVER_THREAD, daemon=True)
            self._thread.start()
            started.wait(30)
            if failure or self.port is None:
                self._thread.join(5)
                self._thread = None
                error = failure[0] if failure else TimeoutError("the phone server did not start")
                raise OSError(f"the phone server could not listen on {self.host}: {error}") from error
            _RUNNING.add(self)
        return self

    def stop(self) -> None:
        """Close every connection and stop listening (waits until the port is free)."""
        with self._lock:
            thread, loop = self._thread, self._loop
            if thread is None:
                return
            if loop is not None and loop.is_running():
                try:
                    asyncio.run_coroutine_threadsafe(self._shutdown(), loop).result(10)
                except Exception:  # noqa: BLE001 - stopping the loop below is what matters
                    pass
                loop.call_soon_threadsafe(loop.stop)
            thread.join(10)
            self._thread = self._loop = self._http = None
            self.port = None
            self._sockets.clear()
            _RUNNING.discard(self)
            with self._ready:
                self._ready.notify_all()

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def clear(self) -> None:
        """Forget the samples nobody has read yet."""
        with self._ready:
            self._buffer.clear()

    def next_sample(self, timeout: float | None = None) -> PhoneSample | None:
        """The oldest sample not read yet; None after ``timeout`` seconds without one."""
        with self._ready:
            if not self._buffer:
                self._ready.wait(timeout)
            return self._buffer.popleft() if self._buffer else None

    def set_listening(self, listening: bool) -> None:
        """Tell the page whether the workbench keeps what it sends (it says so)."""
        self._listening = bool(listening)
        self._broadcast({"type": "state", "listening": self._listening})

    def tell(self, message: dict) -> None:
        """Send ``message`` (a JSON object) to every connected page."""
        self._broadcast(message)

    # -- inside the server's thread -------------------------------------------
    def _broadcast(self, message: dict) -> None:
        loop = self._loop
        if loop is None or not loop.is_running():
            return
        text = json.dumps(message)

        def send():
            for handler in list(self._sockets):
                try:
                    handler.write_message(text)
                except Exception:  # noqa: BLE001 - a closed socket: it is removed on close
                    pass

        loop.call_soon_threadsafe(send)

    def _accept(self, message: PhoneMessage, handler) -> None:
        if message.kind == "hello":
            self.device = message.device
            return
        with self._ready:
            for sample in message.samples:
                if sample.t <= self._last_t:
                    self.stats.out_of_order_samples += 1
                    continue
                self._last_t = sample.t
                if len(self._buffer) >= MAX_BUFFERED_SAMPLES:
                    self._buffer.popleft()
                    self.stats.dropped_samples += 1
                self._buffer.append(sample)
                self.stats.samples += 1
            self._ready.notify_all()

    def _connected(self, handler) -> None:
        # The newest page is the phone: one stream at a time, older pages are closed.
        for other in list(self._sockets):
            other.close(4000, "another page connected")
        self._sockets = {handler}
        self._last_t = -math.inf
        self.stats.connections += 1
        handler.write_message(json.dumps({"type": "state", "listening": self._listening}))

    async def _shutdown(self):
        for handler in list(self._sockets):
            handler.close(1001, "the workbench stopped the phone source")
        if self._http is not None:
            self._http.stop()
            await self._http.close_all_connections()

    def _serve(self, context, started: threading.Event, failure: list):
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        self._loop = loop
        try:
            from tornado.httpserver import HTTPServer
            from tornado.netutil import bind_sockets

            application = _application(self)
            self._http = HTTPServer(application, ssl_options=context, max_header_size=8 * 1024,
                                    max_body_size=1024, idle_connection_timeout=60,
                                    xheaders=False)
            sockets = bind_sockets(self.requested_port, address=self.host, backlog=16)
            self._http.add_sockets(sockets)
            self.port = sockets[0].getsockname()[1]
        except Exception as error:  # noqa: BLE001 - handed to start() in the caller's thread
            failure.append(error)
            started.set()
            loop.close()
            return
        started.set()
        try:
            loop.run_forever()
        finally:
            try:
                loop.run_until_complete(loop.shutdown_asyncgens())
            finally:
                loop.close()


def _quiet_handshakes():
    import logging

    logger = logging.getLogger("tornado.general")
    if not any(isinstance(f, _QuietHandshakes) for f in logger.filters):
        logger.addFilter(_QuietHandshakes())


def _application(server: PhoneServer):
    """The tornado application: the page, the stream, and 403 for everything else."""
    from tornado.web import Application, RequestHandler
    from tornado.websocket import WebSocketHandler

    def token_ok(given: str) -> bool:
        return secrets.compare_digest(given.encode("utf-8", "replace"), server.token.encode())

    class Refuse(RequestHandler):
        def prepare(self):
            server.stats.refused_requests += 1
            self.set_header("Cache-Control", "no-store")
            self.set_status(403)
            self.finish("403: this address needs the workbench's token\n")

        def write_error(self, status_code, **kwargs):
            self.finish(f"{status_code}\n")

    class Page(RequestHandler):
        def prepare(self):
            if self.request.method != "GET" or not token_ok(self.path_args[0]):
                Refuse.prepare(self)

        def get(self, _token):
            nonce = secrets.token_urlsafe(16)
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.set_header("Referrer-Policy", "no-referrer")
            self.set_header("X-Content-Type-Options", "nosniff")
            self.set_header("Content-Security-Policy",
                            f"default-src 'none'; script-src 'nonce-{nonce}'; style-src 'nonce-{nonce}'; "
                            "connect-src 'self'; img-src 'none'; base-uri 'none'; form-action 'none'; "
                            "frame-ancestors 'none'")
            self.finish(_page_template().replace("{{nonce}}", nonce))

        def write_error(self, status_code, **kwargs):
            self.finish(f"{status_code}\n")

    class Stream(WebSocketHandler):
        async def get(self, token):
            if not token_ok(token):
                Refuse.prepare(self)
                return
            if len(server._sockets) >= MAX_CONNECTIONS:
                self.set_status(503)
                self.finish("too many connections\n")
                return
            await super().get(token)

        def open(self, _token):
            server._connected(self)

        def on_message(self, message):
            if self not in server._sockets:
                return
            try:
                parsed = parse_message(message)
            except PhoneMessageError as error:
                server.stats.refused_messages += 1
                server.stats.last_error = str(error)
                try:
                    self.write_message(json.dumps({"type": "error", "message": str(error)}))
                finally:
                    self.close(1008, "message refused")
                return
            server._accept(parsed, self)

        def on_close(self):
            server._sockets.discard(self)

        def write_error(self, status_code, **kwargs):
            self.finish(f"{status_code}\n")

    token = r"/([A-Za-z0-9_\-]{1,64})"
    return Application(
        [(token, Page), (token + r"/ws", Stream), (r".*", Refuse)],
        websocket_max_message_size=MAX_MESSAGE_BYTES,
        websocket_ping_interval=10, websocket_ping_timeout=10,
        log_function=lambda handler: None, compress_response=False,
        serve_traceback=False, static_path=None,
    )


# ---------------------------------------------------------------------------
# The recorder


@dataclass
class _Order:
    kept: deque = field(default_factory=deque)
    state: str = "waiting"     # waiting -> recording -> finishing -> done
    released_at: float | None = None


class PhoneRecorder(OrderThread):
    """Record one order from the phone: from the press of the page's button to its
    release, with PRE_ROLL_S before and POST_ROLL_S after, in a thread.

    The same surface as ``wiimote.ButtonRecorder``: ``start()``, ``wait(timeout)``,
    ``stop()`` -> Recording; every sample is put on ``samples`` and given to
    ``on_sample`` as a ``wiimote.Sample`` (t from the first one, accel in g in the
    remote's frame, B's bit while held) so the live plot moves as the phone does.
    A phone that disconnects while its button is held ends the order:
    ``wiimote.RemoteDisconnected`` with the samples so far.
    """

    waiting_hint = "hold the button on the phone page while moving, then release it"

    def __init__(self, server: PhoneServer, *, on_sample=None, label: str | None = None,
                 max_samples: int = MAX_RECORDING_SAMPLES, rate: float = RATE):
        import queue

        self.server = server
        self.on_sample = on_sample
        self.label = label
        self.max_samples = int(max_samples)
        self.rate = float(rate)
        self.samples = queue.Queue(maxsize=MAX_BUFFERED_SAMPLES)
        self._order = _Order(deque())
        self._stop = threading.Event()
        self._done = threading.Event()
        self._thread = None
        self._error = None
        self._result = None
        self._t0 = None

    @property
    def state(self) -> str:
        return self._order.state

    def start(self) -> "PhoneRecorder":
        if self._thread is not None:
            raise RuntimeError("this recorder was already started")
        self.server.clear()
        self.server.set_listening(True)
        self._thread = threading.Thread(target=self._run, name="workbench-phone-recorder", daemon=True)
        self._thread.start()
        return self

    def _nothing_recorded(self) -> str:
        return "nothing recorded: the button on the phone page was never held"

    def _run(self):
        from workbench.capture.wiimote import RemoteDisconnected, Sample

        order = self._order
        try:
            while not self._stop.is_set() and order.state != "done":
                if order.state != "waiting" and not self.server.running:
                    raise RemoteDisconnected("the phone server stopped during the recording")
                if order.state == "recording" and self.server.connected == 0:
                    raise RemoteDisconnected("the phone disconnected while its button was held")
                sample = self.server.next_sample(timeout=0.1)
                if sample is None:
                    continue
                if order.kept and sample.t <= order.kept[-1].t:
                    # The page was opened again: its clock starts anew.
                    if order.state != "waiting":
                        raise RemoteDisconnected("the phone page was reloaded during the recording")
                    order.kept.clear()
                    self._t0 = None
                if self._t0 is None:
                    self._t0 = sample.t
                in_g = np.asarray(sample.accel) @ PHONE_TO_REMOTE.T / STANDARD_GRAVITY
                live = Sample(sample.t - self._t0, tuple(float(v) for v in in_g),
                              BUTTON_B if sample.held else 0, None)
                try:
                    self.samples.put_nowait(live)
                except Exception:  # noqa: BLE001 - nobody reads the queue: the plot has the callback
                    pass
                if self.on_sample is not None:
                    self.on_sample(live)
                self._step(sample)
        except BaseException as error:  # handed to wait()/stop() in the caller's thread
            self._error = error
        finally:
            try:
                self._result = self._build()
            except ValueError as error:  # too little to make a recording of
                self._result, self._error = None, self._error or error
            self.server.set_listening(False)
            if self._result is not None:
                self.server.tell({"type": "recorded", "seconds": round(self._result.duration, 2)})
            self._done.set()

    def _step(self, sample: PhoneSample):
        order = self._order
        order.kept.append(sample)
        if order.state == "waiting":
            while order.kept and sample.t - order.kept[0].t > PRE_ROLL_S:
                order.kept.popleft()
            if sample.held:
                order.state = "recording"
            return
        if sample.held:
            order.state, order.released_at = "recording", None   # pressed again: same order
        else:
            if order.released_at is None:
                order.released_at = sample.t
            order.state = "finishing"
            if sample.t - order.released_at >= POST_ROLL_S - 1e-9:  # float times in ms / 1000
                order.state = "done"
        if len(order.kept) >= self.max_samples:
            order.state = "done"

    def _build(self) -> Recording | None:
        order = self._order
        if order.state == "waiting" or len(order.kept) < 2:
            return None
        kept = list(order.kept)
        metadata = {"complete": order.state == "done" and len(kept) < self.max_samples,
                    "server": self.server.stats.to_json()}
        if len(kept) >= self.max_samples:
            metadata["cut"] = f"ended after {self.max_samples} samples"
        if self._error is not None:
            metadata["error"] = str(self._error)
        device = f"phone ({self.server.device})" if self.server.device else "phone"
        return phone_recording([s.t for s in kept], [s.accel for s in kept], [s.held for s in kept],
                               rate=self.rate, label=self.label, device=device, metadata=metadata)
