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
track widgets in place, nothing for the tracks that did not change: the same
action plays on, at its own time, with the new keyframes from the next frame
drawn. New values on the same times (an order changed: B, start, the group)
go to this script in one binary message (``send_keyframes``) instead of one
message per track (about 70 for the wave after a change of B, each handled on
its own by the page, with frames drawn between them); the script writes them
into the arrays the tracks already hold, which the action's interpolants
sample, and draws the next frame. The kernel's track widgets take the same
values without sending them (exports and the stored notebook use them).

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
mixer: while an action of it plays (started: enabled, not paused, active; and
a time scale other than 0) and the mixer's clock has not moved for a few
animation frames, it asks the scene for a frame, which starts the loop again.

A held view draws only when its picture changes
-----------------------------------------------
Pause holds an action at a time scale of 0 (see ``playhead.sync_action``), and
pythreejs's loop then goes on drawing the same picture every frame: with
software WebGL (a machine without a GPU, or headless Chromium) that kept the
page's main thread busy drawing and every change waited for the frames before
it (the Deform step's two views drew 4 frames a second). While an action is
held, the script takes its render hook off the scene, and draws the scene once
when the held picture changes: a new time (a seek), new keyframes in place, a
new action. When the action plays again, the hook goes back on from that
frame, without the time it was held (three.js would otherwise add it). Other
changes (a mesh's morph targets, the camera, the orbit controls) draw the
scene through pythreejs's own change events, as before.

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
import numpy as np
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
        // Point every interpolant whose track got new arrays at them; true when one did.
        const refresh = (m) => {
            let changed = false;
            for (const action of m._actions) {
                const tracks = action._clip.tracks, interpolants = action._interpolants;
                for (let i = 0; i < interpolants.length; i++) {
                    const interpolant = interpolants[i], track = tracks[i];
                    if (interpolant.sampleValues !== track.values || interpolant.parameterPositions !== track.times) {
                        interpolant.sampleValues = track.values;
                        interpolant.parameterPositions = track.times;
                        interpolant._cachedIndex = 0;
                        changed = true;
                    }
                }
            }
            return changed;
        };
        const sceneModel = (m) => {
            let top = m.getRoot();
            while (top && top.parent) top = top.parent;
            return top && top.type === "Scene" ? top.ipymodel : null;
        };
        const started = (a, m) => a.enabled && !a.paused && m._isActiveAction(a);
        // A held action (started, time scale 0) draws only when something moved:
        // pythreejs's action redraws its scene after every frame while started,
        // which on a software renderer keeps the page busy drawing the same picture.
        const drawn = new Map();  // action -> the time it was last drawn at while held
        const holdOrRun = (m, scene, newKeyframes) => {
            let draw = newKeyframes;
            for (const a of m._actions) {
                const actionModel = a.ipymodel;
                if (!actionModel || !actionModel.timer || !started(a, m)) { drawn.delete(a); continue; }
                if (a.timeScale === 0) {
                    actionModel.stopListening(scene, "afterRender");
                    if (drawn.get(a) !== a.time) { draw = true; drawn.set(a, a.time); }
                } else if (drawn.has(a)) {  // playing again: the loop from this frame on
                    drawn.delete(a);
                    actionModel.timer.getDelta();  // the held time is not played
                    actionModel.stopListening(scene, "afterRender");
                    actionModel.listenTo(scene, "afterRender", actionModel.animateFrame.bind(actionModel));
                    draw = true;
                }
            }
            if (draw) { m.update(0); scene.trigger("rerender", mixer, {}); }
        };
        let clock = null, still = 0, written = false;  // written: keyframes came in one message
        const keepDrawing = (m, scene) => {
            const playing = m._actions.some((a) => started(a, m) && a.timeScale !== 0);
            still = playing && m.time === clock ? still + 1 : 0;
            clock = m.time;
            if (still < STILL_FRAMES) return;
            still = 0;
            scene.trigger("rerender", mixer, {});
        };
        const tick = () => {
            if (stopped) return;
            try {
                if (mixer && mixer.obj) {
                    const m = mixer.obj, scene = sceneModel(m), newKeyframes = refresh(m) || written;
                    written = false;
                    if (scene) { holdOrRun(m, scene, newKeyframes); keepDrawing(m, scene); }
                }
            } catch (error) { /* an action being made or closed */ }
            requestAnimationFrame(tick);
        };
        // New keyframes of many tracks in one message: written into the arrays the
        // tracks (and so the action's interpolants) already sample, drawn on the next frame.
        model.on("msg:custom", async (content, buffers) => {
            if (!content || content.kind !== "keyframes" || !buffers || !buffers.length) return;
            const raw = buffers[0], bytes = raw instanceof ArrayBuffer ? new Uint8Array(raw)
                : new Uint8Array(raw.buffer, raw.byteOffset, raw.byteLength);
            const data = new Float32Array(bytes.slice().buffer);
            let offset = 0;
            for (let k = 0; k < content.tracks.length; k++) {
                const n = content.lengths[k], values = data.subarray(offset, offset + n);
                offset += n;
                try {
                    const track = await model.widget_manager.get_model(content.tracks[k].slice(PREFIX.length));
                    const target = track.obj && track.obj.values;
                    if (target && target.length === n) { target.set(values); written = true; }
                } catch (error) { /* a closed track */ }
            }
        });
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

    def send_keyframes(self, batch) -> int:
        """Send new values of several keyframe tracks (``batch``: (track widget,
        values (n,) float32) pairs, each on the times the page already holds) in
        one binary message; the script writes them into the tracks' arrays in
        place. Returns the bytes sent."""
        values = [np.ascontiguousarray(v, dtype=np.float32).reshape(-1) for _, v in batch]
        data = np.concatenate(values) if values else np.zeros(0, np.float32)
        self.send({"kind": "keyframes", "tracks": [f"IPY_MODEL_{w.model_id}" for w, _ in batch],
                   "lengths": [int(v.size) for v in values]}, buffers=[data.tobytes()])
        return int(data.nbytes)
