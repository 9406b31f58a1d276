"""GestureRecognizer: one sample per gesture, rejection of left-out gestures,
save/load, named configurations."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.recognition.hmm import GaussianMixtureHMM
from workbench.recognition.recognizer import (CONFIGS, FORMAT_VERSION, UNKNOWN, GestureRecognizer,
                                              Prediction)

from workbench.capture import simulated

KNOWN = ("swipe_left", "swipe_right", "swipe_up", "swipe_down", "push", "pull")
LEFT_OUT = ("circle", "shake")


@pytest.fixture(scope="module")
def one_sample_vocabulary():
    return {name: [simulated.simulate_gesture(name, seed=1)] for name in KNOWN}


@pytest.fixture(scope="module")
def trained(one_sample_vocabulary):
    return GestureRecognizer().fit(one_sample_vocabulary)


def _repetitions(names, seeds=range(20, 24)):
    return [(name, simulated.simulate_gesture(name, seed=seed)) for name in names for seed in seeds]


def test_recognises_new_repetitions_from_one_sample(trained):
    tests = _repetitions(KNOWN)
    predictions = trained.predict_many([recording for _, recording in tests])
    accuracy = np.mean([p.best_label == name for (name, _), p in zip(tests, predictions)])
    assert accuracy >= 0.9
    p = trained.predict(tests[0][1])
    assert isinstance(p, Prediction)
    assert set(p.log_likelihoods) == set(KNOWN)
    assert p.best_label == max(p.log_likelihoods, key=p.log_likelihoods.get)
    assert p.label in (p.best_label, UNKNOWN) and (p.label == UNKNOWN) != p.accepted


def test_rejects_gestures_left_out_of_training(trained):
    known = trained.predict_many([r for _, r in _repetitions(KNOWN)])
    others = trained.predict_many([r for _, r in _repetitions(LEFT_OUT)])
    assert np.mean([p.label == UNKNOWN for p in others]) >= 0.75
    assert np.mean([p.accepted for p in known]) >= 0.5
    # The training samples themselves are always accepted.
    for name in KNOWN:
        p = trained.predict(simulated.simulate_gesture(name, seed=1))
        assert p.accepted and p.label == name


def test_exposes_models_history_and_pipeline(one_sample_vocabulary):
    calls = []
    recognizer = GestureRecognizer(n_iter=4, tol=-np.inf).fit(
        one_sample_vocabulary, on_iteration=lambda label, i, ll: calls.append((label, i, ll)))
    assert set(recognizer.models) == set(KNOWN)
    assert all(isinstance(m, GaussianMixtureHMM) for m in recognizer.models.values())
    assert {label for label, _, _ in calls} == set(KNOWN)
    for label, history in recognizer.training_history.items():
        assert history == [ll for name, _, ll in calls if name == label]
        assert len(history) == 4 and np.all(np.diff(history) >= -1e-6 * abs(history[0]))
    features = recognizer.pipeline.transform([one_sample_vocabulary["push"][0].trimmed().accel])
    assert features.shape == (1, recognizer.settings["n_frames"], recognizer.pipeline.n_components_)


def test_arrays_and_one_axis():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 60)
    shapes = {"up": t, "down": -t, "bump": np.sin(np.pi * t) - 0.5}
    vocabulary = {k: [v + 0.02 * rng.normal(size=t.size) for _ in range(3)] for k, v in shapes.items()}
    for config in ("default", "paper"):
        recognizer = GestureRecognizer(config=config).fit(vocabulary)
        for name, shape in shapes.items():
            p = recognizer.predict((shape + 0.02 * rng.normal(size=t.size))[:, None])
            assert p.best_label == name, config


def test_paper_configuration_is_the_papers_recipe(one_sample_vocabulary):
    paper = CONFIGS["paper"]
    assert (paper["n_states"], paper["n_mix"], paper["covariance_type"]) == (3, 3, "full")
    assert paper["topology"] == "ergodic" and paper["templates"] == "class"
    recognizer = GestureRecognizer(config="paper").fit(one_sample_vocabulary)
    model = recognizer.models["push"]
    assert model.covars_.shape == (3, 3, recognizer.pipeline.n_components_,
                                   recognizer.pipeline.n_components_)
    assert recognizer.predict(one_sample_vocabulary["push"][0]).best_label == "push"


def test_settings_overrides_and_errors():
    assert GestureRecognizer(n_states=5).settings["n_states"] == 5
    assert GestureRecognizer(config="paper", snr=2.0).snr == 2.0
    with pytest.raises(TypeError, match="unknown"):
        GestureRecognizer(n_state=5)
    with pytest.raises(ValueError, match="config"):
        GestureRecognizer(config="best")
    with pytest.raises(ValueError, match="not fitted"):
        GestureRecognizer().predict(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="empty"):
        GestureRecognizer().fit({})
    with pytest.raises(ValueError, match="axes"):
        GestureRecognizer().fit({"a": [np.zeros((10, 3))], "b": [np.zeros((10, 2))]})
    with pytest.raises(ValueError, match="reserved"):
        GestureRecognizer().fit({UNKNOWN: [np.ones((10, 3))]})


def test_one_gesture_vocabulary_has_a_threshold():
    recognizer = GestureRecognizer().fit({"only": [simulated.simulate_gesture("circle", seed=1)]})
    assert np.isfinite(recognizer.thresholds_["only"])
    assert recognizer.predict(simulated.simulate_gesture("circle", seed=1)).accepted


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_save_load_round_trip(trained, tmp_path, suffix):
    path = trained.save(tmp_path / f"model{suffix}")
    loaded = GestureRecognizer.load(path)
    recordings = [r for _, r in _repetitions(KNOWN[:2] + LEFT_OUT, seeds=[30])]
    for a, b in zip(trained.predict_many(recordings), loaded.predict_many(recordings)):
        assert a == b
    assert loaded.settings == trained.settings and loaded.labels_ == trained.labels_
    assert loaded.training_history == trained.training_history
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as data:
            assert json.loads(str(data["header"]))["version"] == FORMAT_VERSION


def test_other_version_and_damaged_files(trained, tmp_path):
    path = trained.save(tmp_path / "model.json")
    state = json.loads(path.read_text())
    state["version"] = FORMAT_VERSION + 1
    other = tmp_path / "other.json"
    other.write_text(json.dumps(state))
    with pytest.raises(ValueError, match="format version"):
        GestureRecognizer.load(other)
    del state["thresholds"]
    state["version"] = FORMAT_VERSION
    missing = tmp_path / "missing.json"
    missing.write_text(json.dumps(state))
    with pytest.raises(ValueError, match="missing.json.*thresholds"):
        GestureRecognizer.load(missing)
    broken = tmp_path / "broken.json"
    broken.write_text(path.read_text()[:500])
    with pytest.raises(ValueError, match="broken.json"):
        GestureRecognizer.load(broken)
    npz = trained.save(tmp_path / "model.npz")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(npz.read_bytes()[:200])
    with pytest.raises(ValueError, match="truncated.npz"):
        GestureRecognizer.load(truncated)
    with pytest.raises(FileNotFoundError, match="nothere"):
        GestureRecognizer.load(tmp_path / "nothere.npz")


def test_top_level_export():
    import workbench

    assert workbench.GestureRecognizer is GestureRecognizer


def test_size_invariant_configuration_ignores_the_size():
    vocabulary = {name: [simulated.simulate_gesture(name, seed=1)] for name in KNOWN}
    recognizer = GestureRecognizer(config="size-invariant").fit(vocabulary)
    for name in ("swipe_left", "push"):
        for size in (0.5, 2.0):
            gesture = simulated.simulate_gesture(name, seed=1).trimmed().accel
            scaled = gesture.mean(axis=0) + size * (gesture - gesture.mean(axis=0))
            p = recognizer.predict(scaled)
            assert p.label == name
            assert p.log_likelihoods[name] == pytest.approx(
                recognizer.predict(gesture).log_likelihoods[name], rel=1e-9)
