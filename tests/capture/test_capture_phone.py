"""The phone source without a browser: message checks, resampling, the
certificate, and the server's refusals, limits and lifetime (a WebSocket
client from tornado plays the hostile page)."""

from __future__ import annotations

import asyncio
import json
import math
import socket
import ssl
import stat
import urllib.error
import urllib.request

import numpy as np
import pytest

from workbench.capture import io as capture_io
from workbench.capture import phone
from workbench.capture.phone import PhoneMessageError, parse_message
from workbench.capture.recording import BUTTON_B


def samples_message(rows) -> str:
    return json.dumps({"type": "samples", "samples": rows})


# ---------------------------------------------------------------------------
# Messages


def test_a_good_message_is_read_in_seconds_and_m_s2():
    message = parse_message(samples_message([[1000.5, 0.1, -0.2, 9.8, 0], [1016.5, 0.2, 0.0, 9.7, 1]]))
    assert message.kind == "samples"
    assert [s.t for s in message.samples] == [1.0005, 1.0165]
    assert message.samples[1].accel == (0.2, 0.0, 9.7) and message.samples[1].held is True


def test_hello_keeps_a_short_printable_device_name():
    message = parse_message(json.dumps({"type": "hello", "device": "Linux; Android 14; Pixel 7\x00<b>" + "x" * 500}))
    assert message.device.startswith("Linux; Android 14; Pixel 7b")
    assert len(message.device) <= phone.MAX_DEVICE_CHARS and "<" not in message.device


@pytest.mark.parametrize("text, words", [
    ("x" * (phone.MAX_MESSAGE_BYTES + 1), "longer than"),
    ("\u00e9" * (phone.MAX_MESSAGE_BYTES // 2 + 1), "longer than"),
    (b"\x00\x01", "binary"),
    ("{not json", "not valid JSON"),
    (samples_message([[0, float("nan"), 0, 0, 0]]).replace("NaN", "NaN"), "not valid JSON"),
    ('{"type": "samples", "samples": [[0, Infinity, 0, 0, 0]]}', "not valid JSON"),
    ('{"type": "samples", "samples": [[0, 1e400, 0, 0, 0]]}', "not valid JSON"),
    ("[1, 2, 3]", "JSON object"),
    ('{"type": "delete everything"}', "unknown message type"),
    ('{"type": "samples", "samples": []}', "non-empty list"),
    ('{"type": "samples", "samples": {"0": 1}}', "non-empty list"),
    (samples_message([[0, 0, 0, 0, 0]] * (phone.MAX_SAMPLES_PER_MESSAGE + 1)), "at most"),
    (samples_message([[0, 0, 0, 0]]), "must be [t_ms"),
    (samples_message([[0, "1", 0, 0, 0]]), "must be a number, got str"),
    (samples_message([[0, True, 0, 0, 0]]), "must be a number, got bool"),
    (samples_message([[0, None, 0, 0, 0]]), "must be a number, got NoneType"),
    (samples_message([[-1, 0, 0, 0, 0]]), "must not be negative"),
    (samples_message([[1e12, 0, 0, 0, 0]]), "beyond"),
    (samples_message([[0, 1e4, 0, 0, 0]]), "beyond"),
    (samples_message([[0, 0, 0, 0, 2]]), "held: must be 0 or 1"),
    (samples_message([[0, 0, 0, 0, 0.5]]), "held: must be 0 or 1"),
    ('{"type": "samples", "samples": [[[[[0]]]]]}', "nested"),
    ('{"type": "hello", "device": 5}', "must be a string"),
])
def test_hostile_messages_are_refused_with_the_reason(text, words):
    with pytest.raises(PhoneMessageError) as raised:
        parse_message(text)
    assert words in str(raised.value)


# ---------------------------------------------------------------------------
# Recordings


def uneven_times(seconds: float, seed: int = 0) -> np.ndarray:
    """Event times as phones give them: 50-100 Hz, every step different."""
    steps = np.random.default_rng(seed).uniform(0.010, 0.020, int(seconds / 0.010))
    t = 12.345 + np.cumsum(steps)
    return t[t < 12.345 + seconds]


def test_uneven_samples_are_resampled_in_g_with_the_original_times_kept():
    t = uneven_times(2.0)
    relative = t - t[0]
    accel = np.column_stack([np.sin(2 * math.pi * relative), 0.5 * relative, np.full_like(t, 9.80665)])
    held = (relative > 0.5) & (relative < 1.5)
    recording = phone.phone_recording(t, accel, held, label="wave", device="phone (test)")
    assert recording.rate == 100.0 and recording.source == "phone" and recording.device == "phone (test)"
    assert np.allclose(np.diff(recording.t), 0.01)
    assert recording.t[-1] <= relative[-1] + 1e-9 and recording.t[-1] > relative[-1] - 0.01
    expected = np.column_stack([np.sin(2 * math.pi * recording.t), 0.5 * recording.t,
                                np.full_like(recording.t, 9.80665)]) / 9.80665
    # linear interpolation of a 1 Hz sine sampled every <= 20 ms: error < (2 pi)^2 * 0.02^2 / 8
    assert np.max(np.abs(recording.accel - expected)) < 0.0021
    assert np.allclose(recording.accel[:, 2], 1.0)
    pressed = recording.pressed()
    assert np.all(recording.buttons[pressed] == BUTTON_B)
    # a resampled instant is held when the latest event before it was
    first, last = np.flatnonzero(held)[[0, -1]]
    assert relative[first] <= recording.t[pressed][0] < relative[first] + 0.01
    assert relative[last] <= recording.t[pressed][-1] < relative[last + 1]
    kept = recording.metadata["phone"]
    assert kept["samples"] == t.shape[0]
    assert np.allclose(kept["original_t_s"], relative, atol=6e-5)
    assert 50 <= kept["median_rate_hz"] <= 100


def test_a_phone_recording_saves_and_loads_as_every_recording(tmp_path):
    t = uneven_times(30.0, seed=3)  # the longest recording: its header still fits
    accel = np.tile([0.0, 0.0, 9.80665], (t.shape[0], 1))
    recording = phone.phone_recording(t, accel, np.ones(t.shape[0], bool), label="still")
    path = capture_io.save_recording(recording, tmp_path / "still.csv")
    loaded = capture_io.load_recording(path)
    assert loaded.source == "phone" and loaded.n_samples == recording.n_samples
    assert loaded.metadata["phone"]["original_t_s"] == recording.metadata["phone"]["original_t_s"]


def test_bad_sample_arrays_are_refused():
    with pytest.raises(ValueError, match="strictly increasing"):
        phone.phone_recording([0.0, 0.0, 0.1], np.zeros((3, 3)), [0, 0, 0])
    with pytest.raises(ValueError, match="shape"):
        phone.phone_recording([0.0, 0.1], np.zeros((2, 2)), [0, 0])


# ---------------------------------------------------------------------------
# The certificate


def test_the_certificate_is_made_once_with_a_private_key(tmp_path):
    certificate, key = phone.ensure_certificate(tmp_path / "phone", ["192.168.1.20"])
    assert stat.S_IMODE(key.stat().st_mode) == 0o600
    assert b"BEGIN CERTIFICATE" in certificate.read_bytes()
    assert not [p for p in (tmp_path / "phone").iterdir() if p.name.startswith(".wb")]
    before = certificate.read_bytes()
    key.chmod(0o644)
    again = phone.ensure_certificate(tmp_path / "phone")
    assert again == (certificate, key) and certificate.read_bytes() == before  # reused
    assert stat.S_IMODE(key.stat().st_mode) == 0o600
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(str(certificate), str(key))  # the pair belongs together


def test_a_bad_address_for_the_certificate_is_refused(tmp_path):
    with pytest.raises(ValueError):
        phone.ensure_certificate(tmp_path, ["evil,DNS:example.com"])


# ---------------------------------------------------------------------------
# The server


def listening_on(port: int) -> bool:
    with socket.socket() as probe:
        probe.settimeout(1)
        return probe.connect_ex(("127.0.0.1", port)) == 0


def insecure() -> ssl.SSLContext:
    context = ssl.create_default_context()
    context.check_hostname = False
    context.verify_mode = ssl.CERT_NONE
    return context


def status_of(url: str) -> int:
    try:
        with urllib.request.urlopen(url, context=insecure(), timeout=10) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


@pytest.fixture
def server(tmp_path):
    with phone.PhoneServer("127.0.0.1", certificate_folder=tmp_path / "cert") as running:
        yield running


def test_nothing_listens_before_start_or_after_stop(tmp_path):
    server = phone.PhoneServer("127.0.0.1", certificate_folder=tmp_path / "cert")
    assert not server.running and server.port is None
    server.start()
    port = server.port
    assert listening_on(port)
    server.stop()
    assert not listening_on(port) and not server.running
    server.stop()  # twice is harmless


def test_only_the_page_with_the_token_is_served(server):
    base = f"https://127.0.0.1:{server.port}"
    assert status_of(server.url) == 200
    assert status_of(server.url + "/") == 403    # not the page's exact address
    wrong = server.token[:-1] + ("A" if server.token[-1] != "A" else "B")
    for path in ("/", f"/{wrong}", f"/{wrong}/ws", "/favicon.ico", f"/{server.token}/../../etc/passwd",
                 "/%2e%2e/%2e%2e/etc/passwd", f"/{server.token}/phone_page.html", f"/{server.token}/ws"):
        assert status_of(base + path) in (403, 400), path
    request = urllib.request.Request(server.url, data=b"x", method="POST")
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(request, context=insecure(), timeout=10)
    assert refused.value.code == 403
    with urllib.request.urlopen(server.url, context=insecure(), timeout=10) as response:
        page = response.read().decode()
        policy = response.headers["Content-Security-Policy"]
    assert "Hold to record" in page and "{{nonce}}" not in page
    assert "default-src 'none'" in policy and response.headers["Referrer-Policy"] == "no-referrer"


async def _talk(url: str, messages, wait_s: float = 0.3):
    """Open the stream, send ``messages``; what came back and the close code."""
    from tornado.httpclient import HTTPRequest
    from tornado.websocket import websocket_connect

    request = HTTPRequest(url, validate_cert=False, headers={"Origin": url.split("/ws")[0].replace("wss", "https")})
    connection = await websocket_connect(request)
    received = []
    for message in messages:
        await connection.write_message(message)
    deadline = asyncio.get_running_loop().time() + wait_s
    while asyncio.get_running_loop().time() < deadline:
        try:
            reply = await asyncio.wait_for(connection.read_message(), deadline - asyncio.get_running_loop().time())
        except asyncio.TimeoutError:
            break
        if reply is None:
            break
        received.append(json.loads(reply))
    code = connection.close_code
    connection.close()
    return received, code


def run_async(coroutine):
    """Run ``coroutine`` on an event loop of its own, in a thread of its own (the
    calling thread may already run one: Playwright's, when the browser tests share the run)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as worker:
        return worker.submit(asyncio.run, coroutine).result()


def talk(server, messages, wait_s: float = 0.3):
    return run_async(_talk(server.url.replace("https", "wss") + "/ws", messages, wait_s))


def test_samples_reach_the_server_and_a_bad_token_is_refused(server):
    received, code = talk(server, [json.dumps({"type": "hello", "device": "test page"}),
                                   samples_message([[10.0, 0, 0, 9.8, 0], [20.0, 1, 0, 9.8, 1]])])
    assert received[0] == {"type": "state", "listening": False} and code is None
    assert server.device == "test page"
    first, second = server.next_sample(1), server.next_sample(1)
    assert (first.t, second.accel, second.held) == (0.01, (1.0, 0.0, 9.8), True)
    from tornado.httpclient import HTTPClientError

    with pytest.raises(HTTPClientError) as refused:
        run_async(_talk(f"wss://127.0.0.1:{server.port}/{'x' * 32}/ws", []))
    assert refused.value.code == 403


@pytest.mark.parametrize("hostile", [
    "x" * (phone.MAX_MESSAGE_BYTES + 10),
    "{not json",
    '{"type": "samples", "samples": [[0, NaN, 0, 0, 0]]}',
    samples_message([[0, "a", 0, 0, 0]]),
    samples_message([[0, 0, 0, 0, 0]] * 1000),
    b"\x00" * 100,
])
def test_a_hostile_page_is_disconnected_and_the_server_goes_on(server, hostile):
    received, code = talk(server, [hostile], wait_s=1.0)
    assert code in (1008, 1009), (received, code)
    if code == 1008:
        assert received[-1]["type"] == "error"
    assert server.next_sample(0.05) is None
    received, code = talk(server, [samples_message([[5.0, 0, 0, 9.8, 0]])])
    assert code is None and server.next_sample(1).t == 0.005  # still serving


def test_a_flood_of_samples_is_held_in_a_bounded_buffer(server):
    rows = [[[float(m * 60 + i), 0, 0, 9.8, 0] for i in range(60)] for m in range(60)]
    talk(server, [samples_message(r) for r in rows], wait_s=1.5)
    kept = 0
    while server.next_sample(0.05) is not None:
        kept += 1
    assert kept == phone.MAX_BUFFERED_SAMPLES
    assert server.stats.dropped_samples == 3600 - phone.MAX_BUFFERED_SAMPLES


def test_samples_going_back_in_time_are_dropped(server):
    talk(server, [samples_message([[30.0, 0, 0, 9.8, 0], [20.0, 0, 0, 9.8, 0], [40.0, 0, 0, 9.8, 0]])])
    assert [server.next_sample(1).t, server.next_sample(1).t] == [0.03, 0.04]
    assert server.stats.out_of_order_samples == 1


def test_a_recording_stops_at_its_sample_limit(server):
    recorder = phone.PhoneRecorder(server, label="long", max_samples=200).start()
    rows = [[float(i * 10), 0, 0, 9.8, 1] for i in range(300)]
    talk(server, [samples_message(rows[i:i + 60]) for i in range(0, 300, 60)], wait_s=1.0)
    recording = recorder.wait(5)
    assert recording.metadata["complete"] is False and "200 samples" in recording.metadata["cut"]
    assert recording.metadata["phone"]["samples"] == 200


def test_a_page_opened_again_restarts_the_wait_and_a_lost_page_ends_the_order(server):
    from workbench.capture.wiimote import RemoteDisconnected

    still = lambda start, n, held=0: [[start + 10.0 * i, 0, 0, 9.8, held] for i in range(n)]
    recorder = phone.PhoneRecorder(server, label="again").start()
    talk(server, [samples_message(still(5000.0, 30))])           # an earlier page, never pressed
    talk(server, [samples_message(still(100.0, 30)), samples_message(still(400.0, 40, 1)),
                  samples_message(still(800.0, 50))], wait_s=1.0)  # the page again, from its t = 0
    recording = recorder.wait(5)
    # Only the new page's events: 30 still, 40 held, 41 until 0.4 s after the release.
    assert recording.metadata["phone"]["samples"] == 111
    assert recording.metadata["phone"]["original_t_s"][-1] == 1.1

    recorder = phone.PhoneRecorder(server, label="cut").start()
    talk(server, [samples_message(still(100.0, 30) + still(400.0, 30, 1))])
    talk(server, [samples_message(still(50.0, 20, 1))], wait_s=0.5)  # reloaded while held
    with pytest.raises(RemoteDisconnected) as ended:   # the order ends with what it has
        recorder.wait(5)
    assert ended.value.recording.pressed().any()
    assert ended.value.recording.metadata["phone"]["samples"] <= 60


def test_a_server_left_running_is_stopped_when_the_process_ends(tmp_path):
    """As at a kernel's shutdown: the process exits without calling stop()."""
    import subprocess
    import sys
    from pathlib import Path

    script = f"""
import atexit, socket
def after_the_workbench():  # registered first, so it runs after the workbench's own exit handler
    probe = socket.socket()
    print('still listening' if probe.connect_ex(('127.0.0.1', server.port or port)) == 0 else 'closed')
atexit.register(after_the_workbench)
from workbench.capture.phone import PhoneServer
server = PhoneServer('127.0.0.1', certificate_folder={str(tmp_path)!r}).start()
port = server.port
print('listening', port, flush=True)
"""
    root = Path(__file__).resolve().parents[2]
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60,
                            cwd=root, env={**__import__("os").environ, "PYTHONPATH": str(root)})
    assert result.returncode == 0, result.stderr
    lines = result.stdout.split("\n")
    assert lines[0].startswith("listening ") and lines[1] == "closed", result.stdout
