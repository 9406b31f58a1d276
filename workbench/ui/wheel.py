"""Zoom a 3D view with ctrl (or cmd) + wheel; a plain wheel scrolls the page.

The orbit controls' own wheel zoom is off (``enableZoom=False``: every pass of
the wheel over a view on the way down the page would zoom it, and three.js's
handler then leaves the event to the page, which scrolls). This widget puts the
zoom back behind a modifier key: a small front-end handler on the view's element
takes a wheel event only when ctrl or cmd is held (so the browser does not zoom
the page either) and sends its direction to the kernel, which moves the camera
as the zoom buttons do.

Why anywidget: ipywidgets has no widget that runs front-end code, and
pythreejs's controls cannot be told to zoom only with a key; anywidget ships a
prebuilt JupyterLab extension and runs the few lines of JavaScript below.

The handler finds its view without an id: the nearest enclosing widget box that
holds a pythreejs view (``.jupyter-threejs``), the first view in it; so the
widget sits in the same box as the view it zooms (``Stage.zoom_buttons``).
"""

from __future__ import annotations

import math

import anywidget
from traitlets import Unicode

__all__ = ["WheelZoom", "WHEEL_STEP", "wheel_factor"]

# One wheel notch (deltaY 100 in Chromium) moves the camera 1.15 times its distance.
WHEEL_STEP = 1.15
MAX_NOTCHES = 4  # a fast spin is cut to this many notches per event

_ESM = r"""
function findView(el) {
  for (let node = el.parentElement; node; node = node.parentElement) {
    const view = node.querySelector('.jupyter-threejs');
    if (view) return view;
  }
  return null;
}

function render({ model, el }) {
  el.style.display = 'none';
  let view = null;
  const onWheel = (event) => {
    if (!(event.ctrlKey || event.metaKey)) return;  // a plain wheel scrolls the page
    event.preventDefault();   // and the browser does not zoom the page
    event.stopPropagation();
    model.send({ kind: 'zoom', delta: event.deltaY, mode: event.deltaMode });
  };
  let tries = 0;
  const attach = () => {
    view = el.isConnected ? findView(el) : null;
    if (view) {
      view.addEventListener('wheel', onWheel, { passive: false, capture: true });
      view.dataset.wheelZoom = model.get('hint');
    } else if (tries++ < 200) {
      setTimeout(attach, 50);
    }
  };
  attach();
  return () => { if (view) view.removeEventListener('wheel', onWheel, { capture: true }); };
}
export default { render };
"""


def wheel_factor(delta: float, mode: int = 0) -> float:
    """The camera distance factor for a wheel event's ``deltaY`` (``mode`` 0:
    pixels, 100 a notch; 1: lines, 3 a notch; 2: pages): above 1 (away) when
    the wheel turns towards the user (positive delta), below 1 (closer) else."""
    delta = float(delta)
    if not math.isfinite(delta) or delta == 0:
        return 1.0
    notches = delta / {0: 100.0, 1: 3.0}.get(int(mode), 1.0)
    notches = max(-MAX_NOTCHES, min(MAX_NOTCHES, notches))
    return WHEEL_STEP ** notches


class WheelZoom(anywidget.AnyWidget):
    """Invisible; calls ``zoom(factor)`` for each ctrl/cmd + wheel over its view."""

    _esm = _ESM
    hint = Unicode("ctrl + wheel zooms").tag(sync=True)

    def __init__(self, zoom, **kwargs):
        super().__init__(**kwargs)
        self._zoom = zoom
        self.on_msg(self._on_message)

    def _on_message(self, _widget, content, _buffers):
        if isinstance(content, dict) and content.get("kind") == "zoom":
            factor = wheel_factor(content.get("delta", 0), content.get("mode", 0))
            if factor != 1.0:
                self._zoom(factor)
