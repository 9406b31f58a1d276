"""Rejection of gestures outside the vocabulary: the pose match it compares
with, its fast paths against the plain ones, the line the app draws, older
model files, and the measured rates on the bundled vocabulary."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import PROJECT_ROOT
from workbench.capture import simulated
from workbench.recognition import evaluate
from workbench.recognition.hmm import ModelBank
from workbench.recognition.model_files import ModelFileError
from workbench.recognition.recognizer import GestureRecognizer, match_pose, match_poses, pose_of

SAMPLE = PROJECT_ROOT / "sample_data" / "gestures"


def _rotation(axis, degrees):
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    angle = np.radians(degrees)
    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


@pytest.fixture(scope="module")
def gesture():
    return simulated.simulate_gesture("circle", seed=3).trimmed().accel


def test_a_sample_matched_to_itself_is_unchanged(gesture):
    assert np.allclose(match_pose(gesture, gesture), gesture, atol=1e-12)


def test_a_tilted_bigger_copy_is_matched_back(gesture):
    mean = gesture.mean(axis=0)
    # a tilt about an axis across gravity: the shortest rotation undoes it exactly
    rotation = _rotation(np.cross(mean, [1.0, 0.0, 0.0]), 25.0)
    copy = mean @ rotation.T + 1.3 * (gesture - mean) @ rotation.T
    assert np.abs(copy - gesture).max() > 0.2
    assert np.allclose(match_pose(copy, gesture), gesture, atol=1e-9)
    # one axis: only the size is matched
    single = gesture[:, :1]
    matched = match_pose(single.mean() + 0.5 * (single - single.mean()), single)
    assert np.allclose(matched, single, atol=1e-12)


def test_many_poses_at_once_equal_one_at_a_time(gesture):
    others = [simulated.simulate_gesture(name, seed=4).trimmed().accel for name in ("push", "shake")]
    means, sizes = zip(*(pose_of(o) for o in others))
    together = match_poses(gesture, np.array(means), np.array(sizes))
    for matched, other in zip(together, others):
        assert np.allclose(matched, match_pose(gesture, other), atol=1e-12)


@pytest.fixture(scope="module")
def recognizer():
    return GestureRecognizer().fit({name: [simulated.simulate_gesture(name, seed=1)]
                                    for name in simulated.GESTURES})


@pytest.fixture(scope="module")
def probes():
    return [simulated.simulate_gesture(name, seed=seed, size=size, tilt_deg=tilt)
            for name in simulated.GESTURES for seed, size, tilt in ((5, 1.0, 0.0), (6, 1.3, 15.0))]


def test_one_recognition_equals_the_batched_path(recognizer, probes):
    # predict() takes the one-pass path (every template on the gesture and its
    # matched copy), predict_many() on many gestures the grouped one.
    batched = recognizer.predict_many(probes)
    for probe, many in zip(probes, batched):
        one = recognizer.predict(probe)
        assert one.label == many.label and one.accepted == many.accepted
        assert one.check == pytest.approx(many.check, abs=1e-9)
        assert one.per_frame == pytest.approx(many.per_frame, abs=1e-9)
        assert one.log_likelihoods == pytest.approx(many.log_likelihoods, abs=1e-7)


def test_paired_scores_equal_separate_forward_passes(recognizer, probes):
    models = [recognizer.templates_[label][0] for label in recognizer.labels_]
    bank = recognizer._one_size_bank()
    features = recognizer.features([probes[0]])[0]
    own = np.stack([features + 0.1 * k for k in range(len(models))])
    paired = bank.score_paired(features, own, end_in_last_state=True)
    plain = ModelBank(models).score(features[None], end_in_last_state=True)[:, 0]
    assert np.allclose(paired[:, 0], plain, rtol=1e-10)
    for k, model in enumerate(models):
        alone = ModelBank([model]).score(own[k][None], end_in_last_state=True)[0, 0]
        assert paired[k, 1] == pytest.approx(alone, rel=1e-10)


def test_the_threshold_line_decides_as_the_check(recognizer, probes):
    from workbench.ui.panels.recognize import confidences

    others = [simulated.simulate_gesture(name, seed=9) for name in ("shake", "circle")]
    partial = GestureRecognizer().fit({name: [simulated.simulate_gesture(name, seed=1)]
                                       for name in simulated.GESTURES if name not in ("shake",
                                                                                      "circle")})
    predictions = recognizer.predict_many(probes) + partial.predict_many(probes + others)
    assert any(not p.accepted for p in predictions) and any(p.accepted for p in predictions)
    for index, p in enumerate(predictions):
        own_threshold = (recognizer if index < len(probes) else partial).thresholds_
        assert p.accepted == (p.check >= own_threshold[p.best_label])
        assert p.accepted == (p.per_frame >= p.threshold)
        assert p.threshold - p.per_frame == pytest.approx(own_threshold[p.best_label] - p.check)
        probabilities, line = confidences(p)
        # the app's bars: the best gesture passes the dashed line exactly when accepted
        assert (probabilities[p.best_label] >= line - 1e-12) == p.accepted


THREE_GESTURES = ("push", "pull", "shake")


def _written_as_version(recognizer, path, version: int):
    """The recogniser saved, its file marked as ``version``: (state, path)."""
    path = recognizer.save(path)
    state = json.loads(path.read_text())
    state["version"] = version
    path.write_text(json.dumps(state))
    return state, path


def test_a_version_2_file_loads_with_its_own_rule(tmp_path, recognizer):
    old = GestureRecognizer(threshold_rule="own", rejection_slack=2.0).fit(
        {name: [simulated.simulate_gesture(name, seed=1)] for name in THREE_GESTURES})
    state, path = _written_as_version(old, tmp_path / "model.json", 2)
    loaded = GestureRecognizer.load(path)
    assert loaded.threshold_rule == "own" and loaded.rejection_slack == 2.0
    probe = simulated.simulate_gesture("push", seed=7)
    assert loaded.predict(probe).check == pytest.approx(old.predict(probe).per_frame)
    state["version"] = 1
    path.write_text(json.dumps(state))
    with pytest.raises(ModelFileError, match="version 1.*reads versions 2, 3, 4"):
        GestureRecognizer.load(path)
    saved = recognizer.save(tmp_path / "new.npz")
    assert GestureRecognizer.load(saved).threshold_rule == "threshold-model"


def test_bundled_vocabulary_rejection_rates():
    # Each gesture of sample_data/gestures left out of training in turn, the
    # first performance of every other gesture training (the README's numbers).
    report = evaluate.evaluate_personal(SAMPLE, rotations=1, rejection_rotations=1,
                                        dtw_variants=["trimmed-raw-no-band"])
    rejection = report["rejection"]
    assert rejection["runs"] == 10
    assert rejection["left_out_rejected"] >= LEFT_OUT_REJECTED
    assert rejection["known_rejected"] <= KNOWN_REJECTED
    assert report["accuracy"] >= 0.9      # measured 0.925 with this training choice


# Measured with the default recipe (see the test above); a change that rejects
# fewer left-out performances or more known ones fails here.
LEFT_OUT_REJECTED, KNOWN_REJECTED = 0.99, 0.16   # measured 1.0 and 0.153


def test_simulated_remote_performances_are_recognized():
    # What the app's Live step performs: the simulated remote (seeds from 1000)
    # against a recogniser trained on the bundled vocabulary's train split.
    from workbench.capture.io import load_vocabulary

    train = load_vocabulary(SAMPLE, split="train")
    recognizer = GestureRecognizer().fit(train)
    tests = [(label, simulated.simulate_gesture(label, seed=seed))
             for label in sorted(train) for seed in range(1000, 1006)]
    predictions = recognizer.predict_many([x for _, x in tests])
    right = [p.label == label for (label, _), p in zip(tests, predictions)]
    # measured 55 of 60 (swipe_down 1001-1004 and swipe_left 1000 are not)
    assert np.mean(right) >= REMOTE_RECOGNIZED
    # every gesture's first performance (seed 1000, the one the Live step makes
    # first) but one: swipe_left's, a swing held further from the sample's tempo
    first = {label: p.label == label for (label, _), p in zip(tests[::6], predictions[::6])}
    assert sum(first.values()) >= len(first) - 1
    # and the same performances are rejected when their gesture is left out
    partial = GestureRecognizer().fit({k: v for k, v in train.items() if k != "circle"})
    outside = partial.predict_many([x for label, x in tests if label == "circle"])
    assert all(p.label == "unknown" for p in outside)


REMOTE_RECOGNIZED = 0.9     # measured 0.917


def test_a_version_3_file_keeps_the_normalized_rule(tmp_path):
    vocabulary = {name: [simulated.simulate_gesture(name, seed=1)] for name in THREE_GESTURES}
    old = GestureRecognizer(threshold_rule="normalized", rejection_slack=1.2).fit(vocabulary)
    loaded = GestureRecognizer.load(_written_as_version(old, tmp_path / "model.json", 3)[1])
    assert loaded.threshold_rule == "normalized" and loaded.rejection_slack == 1.2
    probe = simulated.simulate_gesture("pull", seed=7)
    assert loaded.predict(probe).check == pytest.approx(old.predict(probe).check)
    assert loaded.thresholds_ == pytest.approx(old.thresholds_)
    # the default rule's check is against the threshold model, its line -slack
    new = GestureRecognizer().fit(vocabulary)
    assert set(new.thresholds_.values()) == {0.0}
    assert new.predict(probe).check != pytest.approx(old.predict(probe).check)
