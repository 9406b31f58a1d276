"""How the page draws the 3D views: multisampled where the browser has a GPU,
not where it draws in software.

The views are made with multisampling on (smooth edges at no cost on a GPU).
A browser without a GPU (a virtual machine, a remote desktop, headless
Chromium) draws WebGL on the CPU (SwiftShader, llvmpipe), where 4x
multisampling is most of a frame's cost: with SwiftShader the Exaggerate
step's view took 83 ms a frame with it and 33 ms without, the Deform step's
two views 250 ms and 50 ms, and every change in a view waits for its frame.

So the app asks the page once which renderer draws WebGL (``GraphicsProbe``:
a few lines of JavaScript, an anywidget like the wheel zoom; it makes a
throw-away WebGL context, reads its renderer's name and lets the context go).
When that is a software renderer, every view made since (``register``) and
every view made afterwards draws without multisampling. A view asks pythreejs
for its WebGL context when it is shown, so a step opened after the answer
(the app opens on the Record step, which has no 3D view) draws with the
setting that fits; a view already on screen keeps its own until it is shown
again. The exported standalone page is always multisampled
(``workbench.ui.export``): it is made to be opened anywhere.

No module offers this: pythreejs sets multisampling per renderer when it is
made, and knows nothing of the browser's renderer.
"""

from __future__ import annotations

import re
import weakref

import anywidget
from traitlets import Unicode

__all__ = ["GraphicsProbe", "is_software", "register", "set_multisampling", "multisampling"]

# Names WebGL gives its renderer when it draws on the CPU: Chromium's SwiftShader
# (also through ANGLE: "ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device ...)"),
# Mesa's llvmpipe and softpipe, Windows' "Microsoft Basic Render Driver".
_SOFTWARE = re.compile(r"swiftshader|llvmpipe|softpipe|basic render|software", re.IGNORECASE)

_ESM = r"""
function rendererName() {
  const canvas = document.createElement('canvas');
  const gl = canvas.getContext('webgl2') || canvas.getContext('webgl');
  if (!gl) return 'none';
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
  const lose = gl.getExtension('WEBGL_lose_context');
  if (lose) lose.loseContext();
  return name;
}
function render({ model, el }) {
  el.style.display = 'none';
  if (model.get('renderer')) return;
  try { model.set('renderer', rendererName()); } catch (error) { model.set('renderer', 'unknown'); }
  model.save_changes();
}
export default { render };
"""

_renderers = weakref.WeakSet()
_state = {"multisampling": True}


def is_software(renderer: str) -> bool:
    """Whether WebGL renderer name ``renderer`` is one that draws on the CPU."""
    return bool(_SOFTWARE.search(renderer or ""))


def multisampling() -> bool:
    """Whether views made now get multisampling."""
    return _state["multisampling"]


def register(renderer):
    """Give a pythreejs Renderer the current multisampling and keep it (weakly)
    so a later answer of the page reaches it; returns ``renderer``."""
    renderer._antialias = _state["multisampling"]
    _renderers.add(renderer)
    return renderer


def set_multisampling(on: bool) -> int:
    """Multisampling on or off for every registered view and the views made
    from now on; returns how many views changed."""
    on = bool(on)
    _state["multisampling"] = on
    changed = 0
    for renderer in list(_renderers):
        if renderer._antialias != on:
            renderer._antialias = on
            changed += 1
    return changed


class GraphicsProbe(anywidget.AnyWidget):
    """Reports the page's WebGL renderer (``renderer``, set once by the page);
    a software renderer turns multisampling off (``set_multisampling``).
    Hidden: display it once, anywhere in the app."""

    _esm = _ESM
    renderer = Unicode("", help="the WebGL renderer's name, as the page reports it").tag(sync=True)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.observe(lambda change: set_multisampling(not is_software(change["new"])), "renderer")
