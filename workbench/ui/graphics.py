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

A view draws only while it is on the screen (``DrawWhenSeen``, one per
stage, holding the stage's renderers). pythreejs draws a playing view every
frame wherever it is: scrolled out of sight in a tutorial, or in a step of the
app that is not shown (the steps are a stack, the others hidden). With software
WebGL every such frame costs the page's main thread as much as a visible one:
a tutorial with six playing views kept it busy 2.8 s out of every 3 s, and
every change waited behind those frames. The script watches each renderer
view's element (an IntersectionObserver); while it is off the screen or hidden
the frame is not drawn, but the scene's "afterRender" event still fires, so
the animation goes on (the action advances its mixer on that event) and the
page's clock stays right. A view that comes back on the screen is drawn at
once, as it is at that moment. A view pythreejs has frozen (its WebGL context
handed to another view) stays frozen while it is out of sight, instead of
taking a context back from a view on the screen.

The same script answers the multisampling question for its own views in the
page, before they take their WebGL context, so a tutorial (which shows no
``GraphicsProbe``) draws in software without multisampling too, from its first
view on.

No module offers this: pythreejs sets multisampling per renderer when it is
made, knows nothing of the browser's renderer, and draws every view.
"""

from __future__ import annotations

import re
import weakref

import anywidget
import traitlets
from ipywidgets import Widget, widget_serialization
from traitlets import Unicode

__all__ = ["GraphicsProbe", "DrawWhenSeen", "is_software", "register", "set_multisampling", "multisampling",
           "SOFTWARE_PATTERN"]

# Names WebGL gives its renderer when it draws on the CPU: Chromium's SwiftShader
# (also through ANGLE: "ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device ...)"),
# Mesa's llvmpipe and softpipe, Windows' "Microsoft Basic Render Driver".
SOFTWARE_PATTERN = r"swiftshader|llvmpipe|softpipe|basic render|software"
_SOFTWARE = re.compile(SOFTWARE_PATTERN, re.IGNORECASE)

# The name is asked once per page (a throw-away WebGL context) and kept on the
# page's global object: every stage's script and the probe read the same answer.
_RENDERER_NAME_JS = r"""
function rendererName() {
  if (globalThis.__workbenchWebGLRenderer === undefined) globalThis.__workbenchWebGLRenderer = askRendererName();
  return globalThis.__workbenchWebGLRenderer;
}
function askRendererName() {
  const canvas = document.createElement('canvas');
  const gl = canvas.getContext('webgl2') || canvas.getContext('webgl');
  if (!gl) return 'none';
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
  const lose = gl.getExtension('WEBGL_lose_context');
  if (lose) lose.loseContext();
  return name;
}
"""

_ESM = _RENDERER_NAME_JS + r"""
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


_DRAW_WHEN_SEEN_ESM = _RENDERER_NAME_JS + r"""
const PREFIX = "IPY_MODEL_";
const SOFTWARE = new RegExp(%r, "i");
function drawsInSoftware() {
  try { return SOFTWARE.test(rendererName()); } catch (error) { return false; }
}
// A renderer view draws while its element is on the screen; off it, the frame is
// skipped but "afterRender" still fires, so the animation (which advances on it) goes on.
function drawOnlyWhenSeen(view) {
  if (view.__drawWhenSeen || typeof view.renderScene !== "function" || !view.el) return;
  view.__drawWhenSeen = true;
  const draw = view.renderScene.bind(view);
  let seen = true;  // until the observer first says otherwise
  const observer = new IntersectionObserver((entries) => {
    const now = entries[entries.length - 1].isIntersecting;
    const back = now && !seen;
    seen = now;
    if (back) draw();  // what it shows now, at once
  });
  observer.observe(view.el);
  view.renderScene = function (scene, camera) {
    if (seen) return draw(scene, camera);
    const shown = scene || this.scene;
    if (shown && shown.ipymodel) shown.ipymodel.trigger("afterRender", shown, this.renderer, camera || this.camera);
  };
  view.once("remove", () => observer.disconnect());
}
export default {
  initialize({ model }) {
    let stopped = false;
    const renderers = async () => {
      const found = [];
      for (const ref of model.get("renderers")) {
        try { found.push(await model.widget_manager.get_model(ref.slice(PREFIX.length))); }
        catch (error) { /* a closed view */ }
      }
      return found;
    };
    // Software WebGL: these views take their context without multisampling.
    const settle = async () => {
      if (!drawsInSoftware()) return;
      for (const renderer of await renderers()) {
        if (renderer.get("_antialias")) { renderer.set("_antialias", false); renderer.save_changes(); }
      }
    };
    // Views are made whenever a renderer is displayed: look for new ones now and then.
    const watch = async () => {
      if (stopped) return;
      for (const renderer of await renderers()) {
        for (const pending of Object.values(renderer.views || {})) {
          try { drawOnlyWhenSeen(await pending); } catch (error) { /* a view being removed */ }
        }
      }
      setTimeout(watch, 500);
    };
    model.on("change:renderers", settle);
    settle().then(watch);
    return () => { stopped = true; };
  },
};
""" % SOFTWARE_PATTERN


class DrawWhenSeen(anywidget.AnyWidget):
    """The page script that lets the ``renderers`` (pythreejs Renderers, one
    stage's views) draw only while they are on the screen, and take their WebGL
    context without multisampling where the page draws in software (see the
    module docstring). It lives as a model in the page: never displayed."""

    _esm = _DRAW_WHEN_SEEN_ESM
    renderers = traitlets.List(traitlets.Instance(Widget)).tag(sync=True, **widget_serialization)

    def add(self, renderer) -> None:
        """Watch another view of the stage (``Stage.add_view``)."""
        self.renderers = [*self.renderers, renderer]
