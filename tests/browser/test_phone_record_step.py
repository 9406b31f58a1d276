"""The Record step's Phone source in a real JupyterLab, with a second Chromium
page as the phone: nothing listens in the kernel before the source is chosen;
choosing it shows the address as a QR code and as text; the phone's stream
moves the live plot and its order becomes a recording; choosing another source
stops the server (the phone page says so). Saves the pictures of docs/phone.md."""

from __future__ import annotations

import inspect
import json
import re

import pytest

from tests.listening import listening_ports

from . import lab, session
from .phone import SWIPE, scripted_phone
from .server import recorded_page

pytestmark = pytest.mark.browser

# Run in the kernel: the TCP ports the kernel's own process listens on.
KERNEL_LISTENING = ("import os\n" + inspect.getsource(listening_ports)
                    + "print(sorted(listening_ports()))\n")
KERNEL_CHANNELS = """
import json as _json
from ipykernel import get_connection_info as _info
_c = _json.loads(_info())
print([_c[k] for k in ('shell_port', 'iopub_port', 'stdin_port', 'control_port', 'hb_port')])
"""


def _source(page):
    return page.locator(".widget-dropdown:visible", has=page.locator(".widget-label", has_text="source"))


@pytest.fixture(scope="module")
def record_step(lab_server, browser, artifacts):
    with recorded_page(browser, 1280, 800) as page:
        run = lab.run_notebook(page, lab_server, session.NOTEBOOK, artifacts)
        assert run.errors == []
        session.open_step(page, session.RECORD_STEP)
        yield page


def test_the_phone_records_through_the_record_step(record_step, browser, artifacts):
    page = record_step
    kernel_ports = lambda: set(json.loads(lab.kernel_eval(page, KERNEL_LISTENING)))
    # Before the phone source the kernel listens only on its own ports (the
    # ZMQ channels JupyterLab talks to it on, all on 127.0.0.1).
    own = kernel_ports()
    channels = set(json.loads(lab.kernel_eval(page, KERNEL_CHANNELS)))
    assert channels <= own and len(own - channels) <= 1, (own, channels)
    _source(page).locator("select").select_option(label="Phone (its browser)")
    qr = page.locator(".jp-OutputArea-output img.widget-image:visible").first
    qr.wait_for(timeout=30_000)
    url = lab.kernel_eval(page, "print(app.panel('record').phone.url)").strip()
    assert re.fullmatch(r"https://127\.0\.0\.1:\d+/[A-Za-z0-9_-]{20,}", url), url
    port = int(url.split(":")[2].split("/")[0])
    assert port not in own and kernel_ports() == own | {port}
    assert page.get_by_text(url).first.is_visible()
    box = qr.bounding_box()
    assert box["width"] >= 150 and box["height"] >= 150, box
    page.screenshot(path=str(artifacts / "phone-record-step.png"))

    count = "print(len(app.state.recordings))"
    before = int(lab.kernel_eval(page, count))
    plot = page.locator(".jp-OutputArea-output .bqplot:visible").first
    empty = lab.pixels(plot)
    with scripted_phone(browser, url) as phone:
        phone.start_sensing()
        phone.page.screenshot(path=str(artifacts / "phone-page.png"))
        page.locator(".jp-OutputArea-output button:visible", has_text="Record (phone)").click()
        phone.page.wait_for_function("() => window.__workbenchRemote.state().listening", timeout=15_000)
        drawn = []
        phone.perform(SWIPE, while_held=lambda: drawn.append(lab.pixels(plot)))
        assert lab.changed_fraction(empty, drawn[0]) > 0.01, "the live plot did not move while the phone streamed"
        assert lab.wait_kernel_output(page, count, str(before + 1), 30) == str(before + 1)
        saved = lab.kernel_eval(page, "_r = app.state.recordings[-1]\n"
                                      "print(_r.source, _r.rate, app.panel('record').last_path.exists())")
        assert saved.split() == ["phone", "100.0", "True"]
        phone.page.screenshot(path=str(artifacts / "phone-page-recorded.png"))
        # The QR code, the address and the plot of the phone's swipe on one 1280 x 800 screen.
        _source(page).evaluate("element => element.scrollIntoView({block: 'start'})")
        page.wait_for_timeout(500)
        page.screenshot(path=str(artifacts / "phone-record-step-recorded.png"))
        # Another source: the server stops, the phone page says so, nothing listens.
        _source(page).locator("select").select_option(label="Simulated remote")
        phone.page.wait_for_function("() => document.getElementById('hold').disabled", timeout=15_000)
        assert "stopped the phone source" in phone.status()
        assert not phone.errors
    assert kernel_ports() == own
    assert page.console_log.errors() == []
