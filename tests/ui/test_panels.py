"""The workbench's panels without a browser: widget values are set and buttons
clicked as the front end would, then the session state and the results are checked."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from traitlets import TraitError

from workbench.ui import plots
from workbench.ui.app import Workbench, default_sample_data

SAMPLE = default_sample_data()
CLIP = SAMPLE / "clips" / "wave.bvh"


@pytest.fixture
def bench(tmp_path):
    return Workbench(recordings_dir=tmp_path / "recordings", realtime=False)


def _front_end_event(canvas, event, x, y):
    canvas._handle_frontend_event(None, {"event": event, "x": x, "y": y}, [])


def test_steps_unlock_when_their_inputs_exist(bench):
    keys = [p.key for p in bench.panels]
    assert keys == ["record", "augment", "features", "train", "recognize", "exaggerate", "mesh", "camera",
                    "live"]
    assert bench.next_button.disabled  # augment needs a recording
    assert not bench.go(keys.index("mesh"))  # locked: no result yet
    assert bench.index == 0
    assert "Locked" in bench.panel("mesh").lock_note.value
    for panel in bench.panels:  # every step explains itself in two lines
        assert panel.explanation.count("<br>") == 1


def test_record_with_the_simulated_remote_saves_at_once(bench, tmp_path):
    record = bench.panel("record")
    record.source.value = "simulated"
    record.gesture.value = "circle"
    assert record.label.value == "circle"  # the label follows the gesture...
    record.label.value = "my_circle"
    record.gesture.value = "push"
    record.gesture.value = "circle"
    assert record.label.value == "my_circle"  # ...until the user names it
    record.record_button.value = True          # pressed
    record.capture_thread.join(timeout=20)
    assert record.last_error is None
    assert record.record_button.value is False  # came back up at the release of B
    saved = sorted((tmp_path / "recordings").glob("*.csv"))
    assert len(saved) == 1 and saved[0].name.startswith("my_circle-")
    recording = bench.state.recordings[-1]
    assert recording.label == "my_circle" and recording.source == "simulated"
    assert bench.state.vocabulary["my_circle"] == [recording]
    assert recording.pressed().any()
    # the live plot shows what was recorded, ax ay az
    assert np.asarray(record.live_lines.y).shape == (3, recording.n_samples)
    assert not bench.next_button.disabled
    # a new session on the same folder (a kernel restart) gets it back
    again = Workbench(recordings_dir=tmp_path / "recordings", realtime=False)
    assert list(again.state.vocabulary) == ["my_circle"]
    np.testing.assert_allclose(again.state.vocabulary["my_circle"][0].accel, recording.accel, atol=1e-4)


def test_replay_a_file_and_edit_the_limb_group(bench, tmp_path):
    from workbench.capture.io import save_recording
    from workbench.capture.simulated import simulate_gesture

    path = save_recording(simulate_gesture("push", seed=3), tmp_path / "push.csv")
    record = bench.panel("record")
    record.source.value = "replay"
    record.path.value = str(path)
    record.label.value = "push"
    record.record_button.value = True
    record.capture_thread.join(timeout=20)
    assert [r.source for r in bench.state.recordings] == ["replay"]
    record.group_selectors["push"].value = "left_leg"
    assert bench.state.limb_groups["push"] == "left_leg"


def test_replay_without_a_path_says_so(bench):
    record = bench.panel("record")
    record.source.value = "replay"
    with pytest.raises(ValueError, match="path"):
        record.record_button.value = True
    assert record.record_button.value is False
    assert "path" in record.status.value


def test_drawing_pad_stroke_becomes_a_recording(bench, tmp_path):
    record = bench.panel("record")
    record.source.value = "drawing"
    record.label.value = "stroke"
    ticks = iter(np.arange(0, 10, 0.02))
    record.clock = lambda: float(next(ticks))
    canvas = record.canvas
    _front_end_event(canvas, "mouse_down", 40, 150)
    for x in range(50, 380, 10):
        _front_end_event(canvas, "mouse_move", x, 150 - (x - 40) * 0.2)
    _front_end_event(canvas, "mouse_up", 380, 80)
    assert record.last_error is None
    recording = bench.state.vocabulary["stroke"][0]
    assert recording.source == "drawing" and recording.pressed().any()
    assert len(list((tmp_path / "recordings").glob("stroke-*.csv"))) == 1


def test_augment_and_features_follow_their_sliders(bench):
    record = bench.panel("record")
    record.bundled_button.click()
    assert record.last_error is None
    assert len(bench.state.vocabulary) >= 8 and bench.state.test_vocabulary
    augment = bench.panel("augment")
    augment.copies.value = 7
    assert np.asarray(augment.lines.y).shape[0] == 8  # 7 copies + the original
    spread_low = np.std(np.asarray(augment.lines.y)[:-1] - np.asarray(augment.lines.y)[-1])
    augment.snr.value = 30.0
    assert bench.state.snr == pytest.approx(30.0)
    spread_high = np.std(np.asarray(augment.lines.y)[:-1] - np.asarray(augment.lines.y)[-1])
    assert spread_high < spread_low  # a higher SNR means less noise
    assert bench.go([p.key for p in bench.panels].index("features"))  # the PCA is fitted once shown
    features = bench.panel("features")
    features.n_components.value = 2
    features.n_frames.value = 20
    assert bench.state.pipeline.n_components_ == 2
    assert list(features.variance.x) == ["PC1", "PC2"]
    n_recordings = sum(map(len, bench.state.vocabulary.values()))
    assert len(features.scatter.x) == n_recordings * 20
    assert np.asarray(features.time_lines.y).shape == (2, 20)
    # the scatter's axes: a few round values (whole multiples of one step) within the points
    for axis, values in zip(features.scatter_figure.axes[:2], (features.scatter.x, features.scatter.y)):
        ticks = np.asarray(axis.tick_values)
        step = np.diff(ticks)
        assert 2 <= ticks.size <= 6 and np.allclose(step, step[0])
        assert np.allclose(ticks / step[0], np.round(ticks / step[0]))
        assert ticks.min() >= np.min(values) - 1e-9 and ticks.max() <= np.max(values) + 1e-9
    # the bars of the variance shares: named by their components, round shares up the side
    x_axis, y_axis = features.variance_figure.axes[:2]
    assert x_axis.tick_format is None
    np.testing.assert_allclose(y_axis.tick_values, plots.nice_ticks(0.0, float(np.max(features.variance.y)), 5))


def test_train_and_recognize(bench):
    bench.panel("record").bundled_button.click()
    train = bench.panel("train")
    train.config.value = "paper"  # the paper's settings move the sliders
    assert (train.n_states.value, train.n_mixtures.value) == (3, 3)
    train.config.value = "default"
    assert bench.state.recognizer_config == "default"
    from workbench.recognition.recognizer import CONFIGS

    for trait, setting in (("n_states", "n_states"), ("n_mixtures", "n_mix"), ("n_frames", "n_frames"),
                           ("n_copies", "n_copies"), ("snr", "snr")):
        if CONFIGS["default"][setting] is not None:    # None: a setting the recipe does not use
            assert getattr(bench.state, trait) == CONFIGS["default"][setting], trait  # not clamped
    train.n_iterations.value = 5
    train.train_button.click()
    # the click returns at once: training runs in a thread, the kernel keeps serving widgets
    assert train.thread.is_alive() and train.train_button.disabled
    train.thread.join(timeout=60)
    assert not train.train_button.disabled
    assert train.last_error is None
    assert bench.state.recognizer is not None
    assert train.progress.value == train.progress.max
    curves = bench.state.training_curves
    assert set(curves) == set(bench.state.vocabulary)
    assert all(1 <= len(curve) <= 5 for curve in curves.values())
    assert np.asarray(train.curves.y).shape[0] == len(curves)  # one curve per gesture, drawn
    # no NaN padding for models that stopped early: the front end cannot draw it
    assert np.isfinite(np.asarray(train.curves.y, dtype=float)).all()
    confusion = bench.state.confusion
    assert confusion["matrix"].sum() == sum(map(len, bench.state.test_vocabulary.values()))
    assert confusion["accuracy"] > 0.5
    recognize = bench.panel("recognize")
    recognize.source.value = "simulated"
    recognize.gesture.value = "swipe_up"
    recognize.go.click()
    assert recognize.last_error is None
    prediction = bench.state.prediction
    assert sorted(recognize.bars.x) == sorted(prediction.log_likelihoods)
    shown = np.asarray(recognize.bars.y)
    assert (np.diff(shown) <= 0).all() and 0.0 <= shown.min() and shown.sum() <= 1.0 + 1e-9  # best on top
    assert (recognize.bars.x[0] == prediction.best_label) and recognize.threshold_line.visible
    assert (shown[0] > recognize.threshold_line.x[0]) == prediction.accepted  # the line decides
    assert bench.state.order_ready
    assert bench.state.order_magnitude == pytest.approx(bench.state.measurement.magnitude)
    # A simulated swipe up, recognized by a vocabulary trained on simulated gestures
    # (simulated, seeded: the same every run): the best-scoring model is swipe_up's, it is
    # accepted, and the verdict says so with the order's measured magnitude.
    assert prediction.best_label == "swipe_up" and prediction.accepted
    assert max(prediction.log_likelihoods, key=prediction.log_likelihoods.get) == "swipe_up"
    assert prediction.label == "swipe_up"
    assert "Recognized: <b" in recognize.verdict.value and ">swipe_up</b>" in recognize.verdict.value
    assert f"B = {bench.state.measurement.magnitude:.2f}" in recognize.verdict.value
    # the recogniser was saved beside the recordings; a new session (a kernel restart) reads it
    assert (Path(bench.state.recordings_dir) / "recognizer.npz").exists()
    again = Workbench(recordings_dir=bench.state.recordings_dir, realtime=False)
    assert again.state.recognizer is not None and not again.panel("recognize").refresh_lock()
    replayed = again.panel("recognize").recognize(bench.state.performed)
    assert replayed.log_likelihoods == pytest.approx(prediction.log_likelihoods)
    # "wrong, it was ...": the performance is learned under the chosen gesture and saved at once
    panel = again.panel("recognize")
    assert not panel.wrong.disabled and prediction.label not in panel.correct_label.options
    chosen = "swipe_up" if prediction.label != "swipe_up" else panel.correct_label.options[0]
    panel.correct_label.value = chosen
    before = len(again.state.recognizer.templates_[chosen])
    panel.wrong.click()
    assert panel.last_error is None
    assert len(again.state.recognizer.templates_[chosen]) == before + 1
    assert panel.right.disabled and panel.wrong.disabled        # one answer per recognition
    saved = Workbench(recordings_dir=bench.state.recordings_dir, realtime=False)
    assert len(saved.state.recognizer.templates_[chosen]) == before + 1
    # "right" learns the recognised label
    panel.recognize(bench.state.performed)
    if not panel.right.disabled:
        label = again.state.prediction.label
        count = len(again.state.recognizer.templates_[label])
        panel.right.click()
        assert panel.last_error is None
        assert len(again.state.recognizer.templates_[label]) == min(count + 1, 10)
    # live: a recording that ends is recognised at once, without a click
    from workbench.capture.simulated import simulate_gesture

    recognize.live.value = True
    performed = simulate_gesture("circle", seed=7)
    bench.state.add_recording(performed)
    assert recognize.last_error is None and bench.state.performed is performed
    # Perform live: unlocked by a recogniser and a clip; the clip loops once the step is shown
    keys = [p.key for p in bench.panels]
    assert not bench.go(keys.index("live"))  # no clip yet
    bench.panel("exaggerate").load(CLIP)
    assert bench.go(keys.index("live"))
    live_panel = bench.panel("live")
    live = live_panel.live
    assert live is not None and live.playhead.playing and live.view.stage.action.timeScale == 1.0
    live.playhead.seek(1.0)
    release = live.perform_simulated("swipe_up", seed=3, wait=True)
    assert release.order is not None and release.order.start == pytest.approx(1.0, abs=0.2)
    path = live_panel.export("bvh", bench.state.recordings_dir)
    assert path.exists() and str(path) in bench.state.exports
    assert bench.go(keys.index("mesh")) and not live.playhead.playing  # a hidden step stops


@pytest.fixture
def exaggerated(bench):
    assert bench.go([p.key for p in bench.panels].index("exaggerate"))  # its step on screen
    panel = bench.panel("exaggerate")
    panel.path.value = str(CLIP)
    panel.load_button.click()
    assert panel.last_error is None
    return bench


def test_exaggerate_a_clip_and_switch_to_the_filter(exaggerated):
    bench = exaggerated
    panel = bench.panel("exaggerate")
    state = bench.state
    assert state.result is not None and state.result.method == "paper"
    ghost_ids = {t.name: t.model_id for t in panel.view.stage.action.clip.tracks if t.name.startswith("o")}
    panel.magnitude.value = 3.0
    # the original (the ghost) did not change: its tracks are not sent again
    assert ghost_ids == {t.name: t.model_id for t in panel.view.stage.action.clip.tracks
                         if t.name.startswith("o")}
    assert state.result.order.magnitude == pytest.approx(3.0)
    from workbench.ui.panels.exaggerate import trail_points

    end = trail_points(state.body_map, "right_arm")[0]
    shown = np.asarray(panel.factor_lines.y)
    np.testing.assert_allclose(shown, state.result.factor[:, end].T)
    assert 1.0 < shown.max() <= 3.0 + 1e-9
    view = panel.view
    n_points = state.clip.skeleton.n_points
    n_bones = int((np.asarray(state.clip.skeleton.parents) >= 0).sum())
    assert len(view.tracks) == 2 * (n_points + 3 * n_bones)  # result and ghost
    x_end = np.asarray(state.result.positions)[0] * state.clip.unit_scale
    shown = {t["name"]: t["values"][:3] for t in view.tracks if t["name"].endswith("position")}
    np.testing.assert_allclose([shown[f"xj{i}.position"] for i in range(n_points)], x_end, rtol=1e-5, atol=1e-6)
    assert len(view.stage.action.clip.tracks) == len(view.tracks)
    view.scrub.value = 1.0  # held at 1 s: running at speed 0
    assert view.stage.action.time == pytest.approx(1.0)
    assert view.stage.action.timeScale == 0.0 and not view.stage.action.paused
    view.play_button.click()
    assert view.stage.action.timeScale == 1.0
    view.pause_button.click()
    assert view.stage.action.timeScale == 0.0
    panel.method.value = "caf"
    assert state.result.method == "caf"
    assert bench.go([p.key for p in bench.panels].index("mesh"))


def test_mesh_slider_sends_only_new_weights(exaggerated):
    bench = exaggerated
    assert bench.go([p.key for p in bench.panels].index("mesh"))
    mesh = bench.panel("mesh")
    assert mesh.last_error is None and len(mesh.deformed_view.meshes) == 16
    before = list(mesh.deformed_view.stage.action.clip.tracks)
    geometry = dict(mesh.deformed_view.meshes)
    girth = {t.name: np.asarray(t.values) for t in before if ".morphTargetInfluences[1]" in t.name}
    assert girth["right_hand.morphTargetInfluences[1]"].max() > 0  # the exaggerated arm swells
    assert girth["left_hand.morphTargetInfluences[1]"].max() == 0
    rest = [np.asarray(t.values) for t in mesh.rest_view.stage.action.clip.tracks
            if ".morphTargetInfluences[1]" in t.name]
    assert len(rest) == 16 and all(np.all(w == 0) for w in rest)  # the undeformed one does not
    mesh.expansion.value = 3.3
    assert mesh.deformed_view.meshes == geometry  # geometry is not sent again
    after = list(mesh.deformed_view.stage.action.clip.tracks)
    assert len(before) == len(after) == 16 * 4
    moved = {t.name for t in before if ".morph" not in t.name}
    assert {t.model_id for t in before if t.name in moved} == {t.model_id for t in after if t.name in moved}
    # the girth follows F through the girth targets (MS_i folded in), not new tracks
    assert {t.model_id for t in before} == {t.model_id for t in after}
    assert mesh.deformed_view.target_scales["right_hand"][1] != mesh.rest_view.target_scales["right_hand"][1]
    mesh.expansion.value = 3.4  # the slider keeps to the paper's range...
    assert mesh.expansion.value == bench.state.expansion == pytest.approx(3.3)
    with pytest.raises(TraitError, match="expansion"):  # ...and so does the session
        bench.state.expansion = 3.4


def test_camera_and_exports(exaggerated, tmp_path):
    bench = exaggerated
    assert bench.go([p.key for p in bench.panels].index("camera"))
    camera = bench.panel("camera")
    state = bench.state
    assert camera.last_error is None and state.ground_result is not None
    # One result downstream: the mesh deforms the ground-corrected positions the camera and exports use.
    np.testing.assert_array_equal(state.result.positions, state.ground_result.positions)
    mesh = bench.panel("mesh")
    mesh.flush()  # its step was not opened: draw it now
    shown = mesh._deformed.translations
    np.testing.assert_array_equal(shown, mesh._animation(state.result)[0].translations)
    if state.ground_result.frames_corrected:  # then the result before the correction looks different
        assert not np.allclose(shown, mesh._animation(state.exaggerated)[0].translations)
    camera.distance.value = 4.0
    assert state.camera.distance * state.camera.unit_scale == pytest.approx(4.0)
    facing = state.camera.direction
    camera.side.value = "paper"
    assert "the paper's side" in state.camera.how
    assert abs(float(np.dot(state.camera.direction, facing))) == pytest.approx(1.0)  # same axis, maybe flipped
    camera.weighted.value = True
    assert "size-weighted" in state.camera.how
    camera.ground.value = False
    assert state.ground_result is None and state.result is state.exaggerated
    np.testing.assert_array_equal(mesh._animation(state.result)[0].translations, mesh._deformed.translations)
    camera.folder.value = str(tmp_path / "out")
    for kind in ("bvh", "glb", "html"):
        camera.export_buttons[kind].click()
        assert camera.last_error is None, camera.status.value
    paths = [Path(p) for p in bench.state.exports]
    assert [p.suffix for p in paths] == [".bvh", ".glb", ".html"]

    from workbench.motion.bvh import load_bvh
    assert load_bvh(paths[0]).n_frames == bench.state.clip.n_frames
    assert paths[1].read_bytes()[:4] == b"glTF"
    page = paths[2].read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=", page)  # everything inlined: opens offline
    state = json.loads(re.search(r'widget-state\+json">\n(.*?)\n</script>', page, re.S).group(1))
    models = {entry["model_name"] for entry in state["state"].values()}
    assert {"AnimationActionModel", "VectorKeyframeTrackModel", "RendererModel"} <= models
    morph_tracks = [e for e in state["state"].values() if e["model_name"] == "NumberKeyframeTrackModel"]
    assert len(morph_tracks) == 2 * 16  # the deformed character travels with the page


def test_sliders_follow_the_session_beyond_their_range(bench):
    bench.state.n_frames = 200  # as a recogniser config might ask
    assert bench.panel("features").n_frames.value == 200 and bench.state.n_frames == 200
    bench.state.n_copies = 0
    assert bench.panel("augment").copies.value == 0


def test_the_camera_step_frames_the_whole_walk_and_says_what_it_did(tmp_path):
    """Bundled walk, right leg exaggerated: the ground step makes both of its
    corrections, and the automatic and classic cameras see every joint of every
    frame of the window (perspective projection with the views' fov and aspect)."""
    import numpy as np

    from workbench.adaptation.camera import project
    from workbench.ui.app import default_sample_data
    from workbench.ui.panels.camera import MAIN_SIZE, VIEW_SIZE

    bench = Workbench(recordings_dir=tmp_path / "recordings", realtime=False)
    state = bench.state
    state.order_group, state.order_magnitude = "right_leg", 2.5
    state.order_start, state.order_duration = 0.5, 1.5
    state.camera_distance = 0.5  # too close: every camera moves back as far as needed
    bench.panel("exaggerate").load(default_sample_data() / "clips" / "walk.bvh")
    assert bench.go([p.key for p in bench.panels].index("camera"))  # the step draws once shown
    panel = bench.panel("camera")
    assert panel.last_error is None
    assert "frames corrected" in panel.status.value and "under the floor" in panel.status.value
    first, stop = state.result.window  # the final result, after the ground step
    joints = np.asarray(state.result.positions)[first:stop] * state.clip.unit_scale
    views = {"automatic": (state.camera.in_meters(), MAIN_SIZE)}
    views.update({name: (p, VIEW_SIZE) for name, p in panel.classic_placements.items()})
    for name, (placement, (width, height)) in views.items():
        ndc = project(placement, joints, width / height)
        assert (ndc[..., 2] > 0).all() and np.abs(ndc[..., :2]).max() <= 1.0, name


def test_negative_factor_is_marked_and_the_smoothed_variant_is_one_click_away(exaggerated):
    bench = exaggerated
    panel, state = bench.panel("exaggerate"), bench.state
    with state.hold_trait_notifications():
        state.method = "paper"
        state.order_group, state.order_magnitude = "right_arm", 3.8
        state.order_start, state.order_duration = 0.0, 2.67
    negative = state.negative_factor
    assert negative and panel.last_error is None
    spans = np.asarray(panel.negative_marks.x)
    np.testing.assert_allclose(spans, negative.spans_seconds)
    np.testing.assert_array_equal(panel.negative_marks.y, np.zeros_like(spans))
    assert panel.negative_marks.opacities == [0.85] * len(spans)
    assert "<b>Warning:</b> F(t) falls below 0" in panel.status.value
    assert panel.smooth_button.layout.display is None  # shown
    panel.smooth_button.click()
    assert state.method == "smooth" and panel.method.value == "smooth"
    assert panel.smooth_button.layout.display == "none"
    state.order_magnitude = 2.0  # the smoothed variant stays within [2 - B, B]: no reversal
    assert not state.negative_factor
    assert panel.negative_marks.opacities == [0.0] and "Warning" not in panel.status.value


def test_figure8_grid_is_drawn_while_the_mesh_step_is_not_on_screen(exaggerated):
    mesh = exaggerated.panel("mesh")
    assert not mesh.shown and mesh.character is None  # its update waits for the step
    cells = mesh.show_figure8()
    assert mesh.character is not None and mesh.figure8_box.children
    assert len([key for key in cells if isinstance(key, tuple)]) == 9  # 3 magnitudes x 3 factors


def _descendants(widget):
    yield widget
    for child in getattr(widget, "children", ()) or ():
        yield from _descendants(child)


def test_no_plot_shows_the_pan_and_zoom_toolbar(exaggerated):
    """bqplot draws its toolbar over a figure's title on hover; every plot of every
    step (Figure 8's grid and the live timeline included) goes without it."""
    import bqplot

    bench = exaggerated
    bench.panel("mesh").show_figure8()
    for index, panel in enumerate(bench.panels):
        if not bench.step_buttons[index].disabled:
            bench.go(index)
    figures = [w for w in _descendants(bench.widget) if isinstance(w, bqplot.Figure)]
    assert len(figures) >= 8, f"only {len(figures)} plots found"
    assert [f.title for f in figures if f.display_toolbar] == []
