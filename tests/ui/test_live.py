"""The live performance without a browser: a gesture performed while the clip
plays becomes an order starting at the clip time of the press; only changed
tracks are sent; orders are removable; the performance exports."""

from __future__ import annotations

import numpy as np
import pythreejs as three
import pytest
from ipywidgets.widgets import widget as widget_module

from workbench.ui.app import default_sample_data
from workbench.ui.live import LivePerformance

SAMPLE = default_sample_data()
CLIP = SAMPLE / "clips" / "wave.bvh"


class Clock:
    def __init__(self):
        self.now = 50.0

    def __call__(self):
        return self.now


@pytest.fixture(scope="module")
def recognizer():
    if not (SAMPLE / "gestures").is_dir():
        pytest.skip(f"bundled gestures not found at {SAMPLE / 'gestures'}")
    from workbench.capture.io import load_vocabulary
    from workbench.recognition.recognizer import GestureRecognizer

    return GestureRecognizer.from_recipe("default", n_iter=5).fit(load_vocabulary(SAMPLE / "gestures", split="train"))


@pytest.fixture
def live(recognizer):
    if not CLIP.exists():
        pytest.skip(f"bundled clip not found at {CLIP}")
    live = LivePerformance.from_bvh(CLIP, recognizer, realtime=False)
    clock = Clock()
    live.playhead.clock = clock
    live.playhead.tick_s = None
    live.clock = clock
    return live


def test_an_order_starts_at_the_clip_time_of_the_press(live):
    from workbench.capture.simulated import simulate_gesture

    live.playhead.play()
    live.clock.now += 1.3  # the clip has played 1.3 s
    assert live.press() == pytest.approx(1.3)
    live.clock.now += 0.9  # the gesture takes a while; the clip plays on
    ghost = {t.name: t.model_id for t in live.view.stage.action.clip.tracks if t.name.startswith("o")}
    old_action = live.view.stage.action
    live.view.stage.page_animation().running = True  # as the page says once its script runs
    def animation_models():
        return sum(1 for w in list(widget_module._instances.values())
                   if isinstance(w, (three.KeyframeTrack, three.AnimationClip, three.AnimationAction)))

    models = animation_models()
    release = live.release(simulate_gesture("swipe_right", seed=5))
    assert release.order is not None, release.message
    order = release.order
    assert order.start == pytest.approx(1.3) and order.gesture == "swipe_right"
    assert order.group == live.recognizer.groups["swipe_right"] and order.magnitude > 1
    # the view plays on where it was: the same action, running, its tracks given
    # the new keyframes in place; no new track, clip or action, the ghost's tracks untouched
    action = live.view.stage.action
    assert action is old_action and action.timeScale == 1.0
    assert animation_models() == models
    assert ghost == {t.name: t.model_id for t in action.clip.tracks if t.name.startswith("o")}
    shown = {t.name: np.asarray(t.values) for t in action.clip.tracks}
    expected = {t["name"]: t["values"] for t in live.view.tracks}
    assert all(np.array_equal(shown[name], values) for name, values in expected.items())
    # the exaggerated skeleton's keyframes now differ from its ghost's somewhere
    assert any(not np.allclose(shown["x" + name[1:]], values) for name, values in shown.items()
               if name.startswith("o"))
    # the exaggeration begins at the press: unchanged before, changed inside the window
    first = int(round(1.3 / live.performance.frame_time))
    shown = live.performance.positions  # before the ground constraint: unchanged before the press
    np.testing.assert_allclose(shown[:first], live.performance.original[:first])
    assert not np.allclose(shown[first:first + 10], live.performance.original[first:first + 10])
    # the timeline lists it
    np.testing.assert_allclose(np.atleast_2d(live.timeline_lines.x)[0], [order.start, order.start + order.duration])
    assert "swipe_right" in live.order_rows.children[0].children[0].value


def test_orders_are_removable_and_the_performance_exports(live, tmp_path):
    from workbench.capture.simulated import simulate_gesture

    first = live.release(simulate_gesture("swipe_right", seed=5), pressed_at=0.5).order
    second = live.release(simulate_gesture("push", seed=6), pressed_at=1.0).order
    assert first is not None and second is not None
    assert [o.gesture for o in live.orders] == ["swipe_right", "push"]
    assert len(live.order_rows.children) == 2
    paths = {kind: live.export(kind, tmp_path) for kind in ("bvh", "glb", "html")}
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics

    exported = load_bvh(paths["bvh"])
    replayed = forward_kinematics(exported)
    names = list(exported.skeleton.names)
    index = [names.index(name) for name in live.motion.skeleton.names]  # points looked up by name
    np.testing.assert_allclose(replayed[:, index], live.positions, atol=1e-3)  # the final, grounded one
    assert live.ground_fix is not None
    assert paths["glb"].stat().st_size > 1000 and paths["html"].stat().st_size > 100_000
    live.order_rows.children[0].children[1].click()  # Remove the first
    assert [o.gesture for o in live.orders] == ["push"]
    live.remove(0)
    np.testing.assert_array_equal(live.positions, live.performance.original)
    assert not live.timeline_lines.visible
    with pytest.raises(ValueError, match="perform at least one gesture"):
        live.export("bvh", tmp_path)


def test_an_order_given_directly_is_applied_and_listed(live):
    from workbench.pipeline.orders import TimedOrder

    order = live.add_order(TimedOrder("push", "right_arm", 2.5, 0.5, 1.0))
    assert live.orders == [order] and order.start == pytest.approx(0.5)
    assert not np.allclose(live.positions, live.performance.original)
    assert "push" in live.order_rows.children[0].children[0].value
    with pytest.raises(ValueError):
        live.add_order(TimedOrder("push", "no_such_group", 2.5, 0.5, 1.0))


def test_a_simulated_performance_presses_then_releases(live):
    """The simulated remote's stream through the real driver: B's first held
    sample notes the press, the end of the recording releases."""
    live.playhead.seek(0.8)  # held at 0.8 s: the press is noted there
    release = live.perform_simulated("swipe_up", seed=7, wait=True)
    assert release.order is not None, release.message
    assert release.order.start == pytest.approx(0.8)
    assert live.last_recording is not None and live.last_recording.source == "simulated"
    live.source.value = "replay"
    live.playhead.seek(1.5)
    live.perform()
    live._thread.join(30)
    assert [o.start for o in live.orders] == pytest.approx([0.8, 1.5])


def test_unrecognised_or_too_late_gestures_give_no_order(live):
    from workbench.capture.simulated import simulate_gesture

    end = live.performance.duration
    release = live.release(simulate_gesture("circle", seed=2), pressed_at=end - 0.05)
    assert release.order is None and "fewer than" in release.message
    assert live.orders == []
    assert "fewer than" in live.status.value


WALK_ORDERS = (("swipe_left", "left_arm", 3.0, 0.2, 0.6), ("push", "right_leg", 2.5, 0.9, 0.6))


@pytest.fixture
def walk_performance(recognizer):
    """The walk with two orders on two groups that move in it."""
    from workbench.pipeline.orders import TimedOrder

    walk = SAMPLE / "clips" / "walk.bvh"
    if not walk.exists():
        pytest.skip(f"bundled clip not found at {walk}")
    live = LivePerformance.from_bvh(walk, recognizer, realtime=False)
    for values in WALK_ORDERS:
        live.performance.add(TimedOrder(*values))
    live.show()
    return live


def test_the_exported_gltf_swells_every_order_s_group(walk_performance, tmp_path):
    """Each order's group swells while that order is on (read back from the
    file), nothing else does, and the file lists every order."""
    from workbench.mesh.gltf import read_accessor, read_glb

    live = walk_performance
    groups = {group: live.performance.orders[i] for i, (_, group, *_) in enumerate(WALK_ORDERS)}
    doc, data = read_glb(live.export("glb", tmp_path))
    assert [o["group"] for o in doc["extras"]["orders"]] == list(groups)
    assert [o["start"] for o in doc["extras"]["orders"]] == pytest.approx([o[3] for o in WALK_ORDERS])
    animation = doc["animations"][0]
    times = read_accessor(doc, data, animation["samplers"][0]["input"])
    girth = {}
    for channel in animation["channels"]:
        if channel["target"]["path"] == "weights":
            name = doc["nodes"][channel["target"]["node"]]["name"]
            girth[name] = read_accessor(doc, data, animation["samplers"][channel["sampler"]]["output"])[1::2]
    for group, order in groups.items():
        inside = (times > order.start) & (times < order.start + order.duration)
        frame = live.performance.frame_time  # the window's frames round to the clip's
        outside = (times < order.start - frame) | (times > order.start + order.duration + frame)
        members = set(live.body_map.groups[group].segments)
        assert members and members <= set(girth), group
        for segment in members:
            assert girth[segment][inside].max() > 0.5, f"{segment} ({group}) is not swollen during its order"
            assert np.abs(girth[segment][outside]).max() < 1e-6, f"{segment} swells outside its order"
    others = set(girth) - set().union(*(live.body_map.groups[g].segments for g in groups))
    assert others and all(np.abs(girth[s]).max() < 1e-6 for s in others)


def test_the_exported_page_lists_every_order(walk_performance, tmp_path):
    from workbench.ui.export import assets_missing

    reason = assets_missing()
    if reason:
        pytest.skip(reason)
    page = walk_performance.export("html", tmp_path).read_text()
    for gesture, group, magnitude, start, _ in WALK_ORDERS:
        assert f"<code>{gesture}<\\/code> at {start:.2f} s &rarr; <code>{group}<\\/code>, B = {magnitude:.2f}" in page


def _pad_stroke(start, end, *, seconds=0.68, step_s=0.02):
    """Pointer positions (n, 2) in pixels and their times (n,) of a straight stroke."""
    times = np.arange(0.0, seconds + 1e-9, step_s)
    return np.linspace(start, end, len(times)), times


def test_a_stroke_on_the_drawing_pad_orders_from_the_pen_down(live):
    """The drawing pad as a live source: pen down notes the clip time (the press),
    pen up recognises the stroke; the order starts at the pen-down time. The
    recogniser learnt its gestures from the pad too, as a drawing-pad user's does."""
    from workbench.capture.sources import drawing_to_recording
    from workbench.recognition.recognizer import GestureRecognizer

    strokes = {"stroke_right": ((40, 150), (380, 150)), "stroke_down": ((200, 20), (200, 290)),
               "stroke_left": ((380, 150), (40, 150))}
    vocabulary = {label: [drawing_to_recording(*_pad_stroke(a, b, seconds=0.6), label=label)]
                  for label, (a, b) in strokes.items()}
    live.set_recognizer(GestureRecognizer.from_recipe("default", n_iter=5).fit(vocabulary))
    live.source.value = "drawing"
    assert live.pad_box.layout.display is None and live.perform_button.layout.display == "none"
    live.playhead.play()
    live.clock.now += 0.9  # the clip has played 0.9 s when the pen goes down
    ticks = iter(np.arange(0, 10, 0.02))
    live.pad.clock = lambda: float(next(ticks))
    canvas = live.pad.canvas

    def event(kind, x, y):  # what the browser's canvas sends
        canvas._handle_frontend_event(None, {"event": kind, "x": x, "y": y}, [])

    event("mouse_down", 40, 150)
    assert live.pressed_at == pytest.approx(0.9)
    live.clock.now += 0.6  # the clip plays on while the stroke is drawn
    for x in range(50, 390, 10):  # a swipe to the right
        event("mouse_move", x, 150)
    event("mouse_up", 390, 150)
    release = live.releases[-1]
    assert live.last_recording.source == "drawing"
    assert release.order is not None, release.message
    assert release.label == "stroke_right"
    assert release.order.start == pytest.approx(0.9)
    assert release.order.gesture == release.label and live.orders == [release.order]
    assert f"{release.label}" in live.order_rows.children[0].children[0].value
    live.source.value = "simulated"
    assert live.pad_box.layout.display == "none" and live.perform_button.layout.display is None


def test_an_order_on_a_limb_that_does_not_move_says_so(live):
    """In the wave only the right arm moves: a left-arm order is applied and
    listed, but the status says it changes nothing and why."""
    from workbench.capture.simulated import simulate_gesture

    height = 185.95  # the wave's figure, file units (cm)
    assert live.release(simulate_gesture("swipe_up", seed=3), pressed_at=1.0).order is not None  # recognised
    live.clear()
    live.limb_groups = {**live.limb_groups, "swipe_up": "left_arm"}
    release = live.release(simulate_gesture("swipe_up", seed=3), pressed_at=1.0)
    assert release.order is not None and release.order.group == "left_arm"
    assert release.change < 0.005 * height
    assert "hardly moves" in live.status.value and "left arm" in live.status.value
    live.clear()
    live.limb_groups = {**live.limb_groups, "swipe_up": "right_arm"}
    moving = live.release(simulate_gesture("swipe_up", seed=3), pressed_at=1.0)
    assert moving.change > 0.05 * height and "hardly moves" not in live.status.value
