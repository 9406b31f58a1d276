"""New keyframes for a playing three.js animation without a new clip or action.

A three.js ``AnimationAction`` samples each track of its clip through an
interpolant made with the action, holding the track's ``times`` and ``values``
arrays as they were then. pythreejs applies new ``values`` of a
``KeyframeTrack`` widget by assigning a new typed array to the track, so the
action would go on sampling the old one: before this, new keyframes meant new
track widgets, a new clip and a new action, whose start in the page sends the
state of every node under the action's root back to the kernel (about a
hundred messages for a skeleton, each answered), and the action's own play
state starts over.

``TrackRefresh`` is a few lines of JavaScript (an anywidget, no build step)
that look at the mixer's actions on every animation frame and point every
interpolant whose track got new arrays at them. The kernel then updates the
track widgets in place (one binary array message per changed track, nothing
for the others): the same action plays on, at its own time, with the new
keyframes from the next frame drawn. The widget is never displayed; it lives
as a model in the page (a standalone page without a kernel does not need it:
its tracks are final when the page is written).
"""

from __future__ import annotations

import anywidget
import traitlets
from ipywidgets import Widget, widget_serialization

__all__ = ["TrackRefresh"]

_ESM = r"""
const PREFIX = "IPY_MODEL_";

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
        const tick = () => {
            if (stopped) return;
            try { refresh(); } catch (error) { /* an action being made or closed */ }
            requestAnimationFrame(tick);
        };
        model.on("change:mixer", follow);
        follow();
        requestAnimationFrame(tick);
        return () => { stopped = true; };
    },
};
"""


class TrackRefresh(anywidget.AnyWidget):
    """Keeps every action of the AnimationMixer ``mixer`` sampling its tracks'
    current keyframes in the page (see the module docstring)."""

    _esm = _ESM
    mixer = traitlets.Instance(Widget, allow_none=True).tag(sync=True, **widget_serialization)
