"""What one change of the expansion factor F, a scrub and a pause send to the
browser, counted without a browser: every comm message goes through
``ipywidgets.Widget._send`` and every new widget model is in ``_instances``.

The browser-side latency of these messages is measured by
benchmarks/browser_latency.py; here the message budget that keeps it small is
pinned: an F change makes no widget model (no new keyframe track, clip or
AnimationAction) and sends one target array per segment whose MS_i moved.
"""

from __future__ import annotations

import numpy as np
import pytest
from ipywidgets import Widget
from ipywidgets.widgets import widget as widget_module

from workbench.ui.app import Workbench, default_sample_data
from workbench.ui.panels.mesh import GIRTH
from workbench.ui.view3d import MeshView, SkeletonView

CLIP = default_sample_data() / "clips" / "wave.bvh"


class Sent:
    """Records every comm message (widget, message, buffers) while active."""

    def __init__(self, monkeypatch):
        self.messages: list = []
        original = Widget._send

        def record(widget, msg, buffers=None):
            self.messages.append((widget, msg, list(buffers or [])))
            return original(widget, msg, buffers=buffers)

        monkeypatch.setattr(Widget, "_send", record)

    def clear(self):
        self.messages.clear()

    @property
    def bytes(self) -> int:
        return sum(memoryview(b).nbytes for _, _, buffers in self.messages for b in buffers)

    def updates(self, widget) -> list[dict]:
        return [msg["state"] for w, msg, _ in self.messages if w is widget and msg["method"] == "update"]


@pytest.fixture
def mesh_panel(tmp_path):
    bench = Workbench(recordings_dir=tmp_path / "recordings", realtime=False)
    exaggerate = bench.panel("exaggerate")
    exaggerate.path.value = str(CLIP)
    exaggerate.load_button.click()
    assert exaggerate.last_error is None
    assert bench.go([p.key for p in bench.panels].index("mesh"))  # the step draws once shown
    mesh = bench.panel("mesh")
    assert mesh.last_error is None and mesh.deformed_view.stage.action is not None
    return bench, mesh


def _freeze(action, seconds):
    """What tests/browser/session.py does to hold the mesh on one frame."""
    with action.hold_sync():
        action.timeScale = 0.0
        action.time = seconds
    action.play()


def test_an_f_change_makes_no_model_and_sends_a_few_arrays(mesh_panel, monkeypatch):
    bench, mesh = mesh_panel
    view = mesh.deformed_view
    action = view.stage.action
    _freeze(action, 1.0)
    hierarchy = mesh._deformed.hierarchy
    moving = [name for name, i in zip(mesh.character.names, hierarchy) if i >= 1]  # MS_i = B + i F
    assert moving, "the order's group has no segment whose swelling depends on F"
    models = len(widget_module._instances)
    sent = Sent(monkeypatch)
    mesh.expansion.value = 3.3 if bench.state.expansion != 3.3 else 1.2
    assert mesh.last_error is None
    assert len(widget_module._instances) == models  # no track, clip or action made
    assert view.stage.action is action and action.timeScale == 0.0 and action.time == 1.0
    targets = {view.meshes[name].geometry.morphAttributes["position"][GIRTH]: name for name in moving}
    array_messages = [(w, msg) for w, msg, buffers in sent.messages if buffers]
    assert {targets.get(w) for w, _ in array_messages} == set(moving)  # one array per moving segment
    assert all(list(msg["state"]) == ["array"] for _, msg in array_messages)
    assert len(array_messages) == len(moving)
    # besides them: the slider's value and the status line, nothing sent to the animation
    assert len(sent.messages) <= len(moving) + 3, [(type(w).__name__, m["state"]) for w, m, _ in sent.messages]
    assert not any(type(w).__name__.endswith(("KeyframeTrack", "AnimationClip", "AnimationAction"))
                   for w, _, _ in sent.messages)
    vertices = sum(len(view.meshes[name].geometry.attributes["position"].array) for name in moving)
    assert sent.bytes == vertices * 3 * 4  # float32 positions of the moving targets, nothing more
    sent.clear()
    mesh.expansion.value = mesh.expansion.value  # the same F again sends nothing
    assert not any(buffers for _, _, buffers in sent.messages)


@pytest.mark.parametrize("expansion", [1.2, 3.3])
def test_the_view_still_shows_base_plus_weighted_targets(mesh_panel, expansion):
    """The view's tracks and targets rebuild workbench.mesh's vertices exactly:
    base + w1 * length + w2 * girth (MS_i folded into the girth target)."""
    bench, mesh = mesh_panel
    mesh.expansion.value = expansion
    from workbench.mesh.deform import deform, morph_targets

    character = mesh.character
    deformed = deform(character, bench.state.result, bench.state.body_map, expansion=expansion)
    morph = morph_targets(character, deformed)
    truth = morph.reconstruct(character.vertices) * character.unit_scale  # (F, S, V, 3), metres
    view = mesh.deformed_view
    tracks = {t.name: np.asarray(t.values) for t in view.stage.action.clip.tracks}
    frames = mesh._animation(bench.state.result)[1].frames
    peak = int(np.argmax(deformed.fade[frames]))  # the keyframe where the swelling is strongest
    for s, name in enumerate(character.names):
        geometry = view.meshes[name].geometry
        base = np.asarray(geometry.attributes["position"].array, dtype=np.float64)
        targets = [np.asarray(t.array, dtype=np.float64) - base for t in geometry.morphAttributes["position"]]
        weights = [tracks[f"{name}.morphTargetInfluences[{m}]"][peak] for m in range(2)]
        shown = base + weights[0] * targets[0] + weights[1] * targets[1]
        np.testing.assert_allclose(shown, truth[frames[peak], s], atol=2e-5, err_msg=name)
    assert np.abs(truth[frames[peak]] - character.vertices * character.unit_scale).max() > 1e-3


def test_scale_target_sends_only_changed_factors(monkeypatch):
    view = MeshView(100, 100)
    base = np.eye(3)
    view.build([{"name": name, "vertices": base, "normals": base, "faces": np.array([[0, 1, 2]]),
                 "morph_targets": [base * 2, base + 0.5]} for name in ("a", "b")])
    sent = Sent(monkeypatch)
    assert view.scale_target(1, {"a": 3.0, "b": 1.0}) == ["a"]
    target = view.meshes["a"].geometry.morphAttributes["position"][1]
    np.testing.assert_allclose(target.array, base + 3.0 * 0.5)
    assert len(sent.updates(target)) == 1 and len(sent.messages) == 1
    np.testing.assert_allclose(view.meshes["a"].geometry.morphAttributes["position"][0].array, base * 2)
    assert view.scale_target(1, {"a": 3.0}) == []
    assert view.scale_target(1, {"a": 0.0}) == ["a"]
    np.testing.assert_allclose(target.array, base)  # factor 0: the target is the base
    with pytest.raises(ValueError, match="'b'.*finite"):
        view.scale_target(1, {"b": float("nan")})


def _skeleton_view():
    rng = np.random.default_rng(1)
    view = SkeletonView(160, 120)
    positions = np.cumsum(rng.normal(scale=0.1, size=(31, 3, 3)), axis=0)
    view.show(positions, 1 / 30, [-1, 0, 1])
    return view


def test_seek_and_pause_hold_the_frame(monkeypatch):
    """pythreejs's play() sets paused = false in the browser whatever the model
    says, so a held frame is a running action at time scale 0."""
    view = _skeleton_view()
    action = view.stage.action
    models = set(widget_module._instances)
    sent = Sent(monkeypatch)
    view.scrub.value = 0.5
    assert action.time == pytest.approx(0.5) and action.timeScale == 0.0 and not action.paused
    # one state update (the time; the time scale is already 0: the view is held), and no
    # play: the action was started when it was made (each play makes the page send every
    # node back); the page's clock is told the kernel moved the view
    assert [sorted(state) for state in sent.updates(action)] == [["time"]]
    customs = [msg["content"] for w, msg, _ in sent.messages if w is action and msg["method"] == "custom"]
    assert customs == []
    assert all(w is action or w is view.scrub or w is view.playhead.browser for w, _, _ in sent.messages)
    view.seek(5.0)  # past the end: held on the last frame
    assert action.time == pytest.approx(view.duration)
    view.play()
    assert action.timeScale == 1.0 and not action.paused
    view.pause()
    assert action.timeScale == 0.0 and not action.paused  # paused would not apply a new time
    view.seek(0.25)
    assert action.timeScale == 0.0 and action.time == pytest.approx(0.25)
    # nothing made but, at the first Play, the page script that keeps the view drawing
    made = [w for key, w in widget_module._instances.items() if key not in models]
    assert sorted(type(w).__name__ for w in made) == ["Layout", "PageAnimation"]
    assert view.stage.page_animation() in made


def test_the_page_script_gets_what_it_needs_to_follow_f(mesh_panel):
    """GirthInPage holds each segment's girth target and base, its place in the
    group and the factor it was sent with; the page's update (the target about
    its base, times new factor / old factor) gives the kernel's array for the new F."""
    bench, mesh = mesh_panel
    view, script = mesh.deformed_view, mesh.girth_in_page
    names = mesh.character.names
    assert script.slider is mesh.expansion and script.scene is view.stage.scene
    old = {n: np.asarray(view.meshes[n].geometry.morphAttributes["position"][GIRTH].array, dtype=np.float64)
           for n in names}
    old_factors = list(script.factors)
    assert old_factors == [view.target_scales[n][GIRTH] for n in names]
    new_f = 3.3 if bench.state.expansion != 3.3 else 1.2
    mesh.expansion.value = new_f
    assert script.factors == [view.target_scales[n][GIRTH] for n in names]
    for k, name in enumerate(names):
        geometry = view.meshes[name].geometry
        base = np.asarray(geometry.attributes["position"].array, dtype=np.float64)
        kernel = np.asarray(geometry.morphAttributes["position"][GIRTH].array, dtype=np.float64)
        if script.steps[k] < 0:  # not in the group: left alone, by the page and the kernel
            assert script.factors[k] == old_factors[k]
            np.testing.assert_array_equal(kernel, old[name])
            continue
        factor = script.magnitude + script.steps[k] * new_f  # MS_i = B + i F, as the page computes it
        assert factor == pytest.approx(script.factors[k])
        in_page = base + (old[name] - base) * (factor / old_factors[k])
        np.testing.assert_allclose(in_page, kernel, atol=1e-5, err_msg=name)
