"""The F slider applied in the page: the Deform step's girth follows F on the
next frame, before the kernel has answered.

F (the expansion factor) only changes MS_i = B + i * F, the factor each group
segment's girth morph target is scaled by about its base
(``MeshView.scale_target``: target = base + MS_i * delta). Through the kernel a
move of the slider is a round trip (the value up, one array per changed
segment back) and then a frame; the page can do the arithmetic itself, since
it holds every array involved. This script (an anywidget, as the wheel zoom)
listens to the slider's model in the page and, on a new value, writes
``base + (B + i * F) * delta`` into each group segment's girth target, marks it
for upload and draws the scene. ``delta`` comes from the target as last set
(its array minus the base, divided by its factor then), so nothing is sent
twice. The kernel still receives the value and sends the same arrays, which
keeps its widgets (and an exported page) right, and corrects any rounding.

A page without a kernel has no slider to follow: the script is left out of the
exported page with the other kernel-only widgets (``workbench.ui.export``).
"""

from __future__ import annotations

import anywidget
import traitlets
from ipywidgets import Widget, widget_serialization

__all__ = ["GirthInPage"]

_ESM = r"""
const PREFIX = "IPY_MODEL_";
async function resolve(model, ref) {
  if (!ref) return null;
  const found = await model.widget_manager.get_model(ref.slice(PREFIX.length));
  if (found.initPromise) await found.initPromise;
  return found;
}
export default {
  initialize({ model }) {
    let slider = null, scene = null, segments = [], generation = 0;
    const follow = async () => {
      const mine = ++generation;
      try {
        const [s, sc, targets, bases] = await Promise.all([
          resolve(model, model.get("slider")), resolve(model, model.get("scene")),
          Promise.all(model.get("targets").map((r) => resolve(model, r))),
          Promise.all(model.get("bases").map((r) => resolve(model, r)))]);
        if (mine !== generation) return;
        if (slider) slider.off("change:value", apply);
        slider = s; scene = sc;
        const steps = model.get("steps"), factors = model.get("factors");
        segments = targets.map((target, k) => ({target, base: bases[k], step: steps[k], factor: factors[k]}));
        if (slider) slider.on("change:value", apply);
      } catch (error) { slider = null; segments = []; /* closed widgets: the kernel's path only */ }
    };
    // The kernel's arrays arrive with their factors: from then on, deltas are taken from them.
    const kernelFactors = () => {
      const factors = model.get("factors");
      segments.forEach((segment, k) => { segment.factor = factors[k]; });
    };
    const apply = () => {
      const F = Number(slider.get("value")), B = Number(model.get("magnitude"));
      let drawn = false;
      for (const segment of segments) {
        if (!(segment.step >= 0) || !segment.target || !segment.target.obj || !segment.base || !segment.base.obj) continue;
        const factor = B + segment.step * F;
        const target = segment.target.obj, base = segment.base.obj.array, values = target.array;
        if (!(segment.factor > 0) || factor === segment.factor || values.length !== base.length) continue;
        const ratio = factor / segment.factor;
        for (let i = 0; i < values.length; i++) values[i] = base[i] + (values[i] - base[i]) * ratio;
        target.needsUpdate = true;
        segment.factor = factor;
        drawn = true;
      }
      if (drawn && scene) scene.trigger("rerender", model, {});
    };
    model.on("change:slider change:scene change:targets change:bases change:steps", follow);
    model.on("change:factors", kernelFactors);
    follow();
    return () => { generation++; if (slider) slider.off("change:value", apply); };
  },
};
"""


class GirthInPage(anywidget.AnyWidget):
    """Scales the girth targets ``targets`` (BufferAttributes, one per segment,
    about the segments' ``bases``) to ``magnitude + steps[k] * F`` in the page
    whenever the ``slider`` (F) moves; ``steps[k]`` is segment k's place in the
    group (-1: not in it, left alone); ``factors`` are the factors the targets
    were last sent with, and ``scene`` is drawn after a change."""

    _esm = _ESM
    slider = traitlets.Instance(Widget, allow_none=True).tag(sync=True, **widget_serialization)
    scene = traitlets.Instance(Widget, allow_none=True).tag(sync=True, **widget_serialization)
    targets = traitlets.List(traitlets.Instance(Widget)).tag(sync=True, **widget_serialization)
    bases = traitlets.List(traitlets.Instance(Widget)).tag(sync=True, **widget_serialization)
    steps = traitlets.List(traitlets.Float()).tag(sync=True)
    factors = traitlets.List(traitlets.Float()).tag(sync=True)
    magnitude = traitlets.Float(0.0).tag(sync=True)
