"""What keeps a stage's animation right in the page: new keyframes sampled by
the playing action, and the render loop that plays it running.

New keyframes without a new clip or action
------------------------------------------
A three.js ``AnimationAction`` samples each track of its clip through an
interpolant made with the action, holding the track's ``times`` and ``values``
arrays as they were then. pythreejs applies new ``values`` of a
``KeyframeTrack`` widget by assigning a new typed array to the track, so the
action would go on sampling the old one: before this, new keyframes meant new
track widgets, a new clip and a new action, whose start in the page sends the
state of every node under the action's root back to the kernel (about a
hundred messages for a skeleton, each answered), and the action's own play
state starts over. Here a few lines of JavaScript (an anywidget, no build
step) look at the mixer's actions on every animation frame and point every
interpolant whose track got new arrays at them. The kernel then updates the
track widgets in place (one binary array message per changed track, nothing
for the others): the same action plays on, at its own time, with the new
keyframes from the next frame drawn.

The render loop
---------------
pythreejs advances a mixer only after a frame of its scene is drawn (the
action listens to the scene's "afterRender" and then asks for the next
frame), so the loop lives only as long as every frame leads to the next. In a
page that has made and reclaimed many views (every step of the app opened,
renderers handed from view to view by pythreejs's pool of eight WebGL
contexts) it was seen to stop: the action running, its render hook in place,
the view healthy, and no frame drawn any more, so Play and Pause (which only
change the action's time scale) moved nothing. The script also watches the
mixer: while an action of it is started (enabled, not paused, active; held at
a time scale of 0 counts, since new keyframes must still be drawn) and the
mixer's clock has not moved for a few animation frames, it asks the scene for
a frame, which starts the loop again.

The widget is never displayed; it lives as a model in the page. It is made
on demand (``Stage.page_animation``: at the first Play, Pause or in-place
update), when the page is idle rather than busy making a new view's models:
anywidget reports a script that has not started within 2 s as an error. A
standalone page without a kernel does not have it. Keyframes are changed in
place only once the page says the script runs (``running``); until then (the
first change, or a page whose script did not start) a new clip and action are
made, as before.
"""

from __future__ import annotations

import anywidget
import traitlets
from ipywidgets import Widget, widget_serialization

__all__ = ["PageAnimation", "STILL_FRAMES"]

#: animation frames without a move of the mixer's clock before the scene is asked for a frame
STILL_FRAMES = 4

_ESM = r"""
const PREFIX = "IPY_MODEL_";
const STILL_FRAMES = %d;

export default {
    initialize({ model }) {
        let mixer = null, stopped = false;
        const follow = async () => {
            const wanted = model.get("mixer");
            mixer = null;
            if (!wanted) return;
            try {
                const found = await model.widget_manager.get_model(wanted.slice(PREFIX.length));
                if (found.initPromise) await found.initPromise;
                if (model.get("mixer") === wanted) mixer = found;
            } catch (error) { /* a closed widget: nothing to refresh */ }
        };
        const refresh = () => {
            if (!mixer || !mixer.obj) return;
            for (const action of mixer.obj._actions) {
                const tracks = action._clip.tracks, interpolants = action._interpolants;
                for (let i = 0; i < interpolants.length; i++) {
                    const interpolant = interpolants[i], track = tracks[i];
                    if (interpolant.sampleValues !== track.values || interpolant.parameterPositions !== track.times) {
                        interpolant.sampleValues = track.values;
                        interpolant.parameterPositions = track.times;
                        interpolant._cachedIndex = 0;
                    }
                }
            }
        };
        let clock = null, still = 0;
        const keepDrawing = () => {
            if (!mixer || !mixer.obj) return;
            const m = mixer.obj;
            const started = m._actions.some((a) => a.enabled && !a.paused && m._isActiveAction(a));
            still = started && m.time === clock ? still + 1 : 0;
            clock = m.time;
            if (still < STILL_FRAMES) return;
            still = 0;
            let top = m.getRoot();
            while (top && top.parent) top = top.parent;
            if (top && top.type === "Scene" && top.ipymodel) top.ipymodel.trigger("rerender", mixer, {});
        };
        const tick = () => {
            if (stopped) return;
            try { refresh(); keepDrawing(); } catch (error) { /* an action being made or closed */ }
            requestAnimationFrame(tick);
        };
        model.on("change:mixer", follow);
        follow().then(() => { model.set("running", true); model.save_changes(); });
        requestAnimationFrame(tick);
        return () => { stopped = true; };
    },
};
"""


class PageAnimation(anywidget.AnyWidget):
    """Keeps every action of the AnimationMixer ``mixer`` sampling its tracks'
    current keyframes in the page, and its scene drawn while one is started
    (see the module docstring)."""

    _esm = _ESM % STILL_FRAMES
    mixer = traitlets.Instance(Widget, allow_none=True).tag(sync=True, **widget_serialization)
    #: set by the page once its script runs: until then new keyframes go in a new clip and action
    running = traitlets.Bool(False).tag(sync=True)
