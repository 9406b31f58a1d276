"""The Record step's phone source: the phone page's server while the source is in
use, and its address as a QR code and as text.

``PhoneControls.show()`` starts a ``workbench.capture.phone.PhoneServer`` (a
fresh token and port each time) and draws the address; ``hide()`` stops it,
so nothing listens while another source is chosen or the Record step is not
on screen. ``source(label)`` is the ``PhoneSource`` the record button uses.
"""

from __future__ import annotations

import html
import io

import ipywidgets as widgets

from workbench.capture.phone import HOLDING, PhoneServer
from workbench.capture.sources import PhoneSource

QR_SCALE = 5


def qr_png(text: str, scale: int = QR_SCALE) -> bytes:
    """``text`` as a QR code in PNG (segno: error correction M, a 4-module quiet zone)."""
    import segno

    buffer = io.BytesIO()
    segno.make(text, error="m").save(buffer, kind="png", scale=scale, border=4)
    return buffer.getvalue()


class PhoneControls:
    """The phone's address (QR code and text) and the server behind it.

    host / port / certificate_folder: as ``PhoneServer`` (default: the local
    network address, a free port, the user's data folder).
    """

    def __init__(self, host: str | None = None, port: int = 0, certificate_folder=None):
        self.host, self.port, self.certificate_folder = host, int(port), certificate_folder
        self.server: PhoneServer | None = None
        self.qr = widgets.Image(format="png", layout={"width": "180px", "height": "180px"})
        self.address = widgets.HTML()
        self.box = widgets.HBox([self.qr, self.address], layout={"align_items": "center"})

    @property
    def url(self) -> str | None:
        return self.server.url if self.server is not None and self.server.running else None

    def show(self) -> str:
        """Start the server (if it is not running) and show its address; the URL."""
        if self.url is None:
            self.server = PhoneServer(self.host, self.port,
                                      certificate_folder=self.certificate_folder).start()
        url = self.url
        self.qr.value = qr_png(url)
        local = self.server.host.startswith("127.")
        reach = ("Only this computer can open it (it listens on 127.0.0.1)." if local else
                 "The phone must be on the same network as this computer (a phone's own hotspot "
                 "works when the network keeps its devices apart).")
        self.address.value = (
            "<div style='font-size:15px;line-height:1.45;max-width:560px'>"
            "<b>Scan the code with the phone's camera</b>, or open<br>"
            f"<code style='font-size:14px;user-select:all'>{html.escape(url)}</code><br>"
            f"{reach} The browser warns about the certificate the workbench made for itself: "
            "accept it (Advanced, then Proceed). Hold the phone "
            f"{html.escape(HOLDING)}, press Record here, then hold the button on the phone "
            "while you move.</div>")
        return url

    def hide(self) -> None:
        """Stop the server: the address no longer answers (a new one is made next time)."""
        if self.server is not None:
            self.server.stop()
        self.server = None
        self.qr.value = b""
        self.address.value = ""

    def source(self, label: str | None = None) -> PhoneSource:
        """The source the record button starts (on the running server)."""
        if self.url is None:
            self.show()
        return PhoneSource(self.server, label=label)
