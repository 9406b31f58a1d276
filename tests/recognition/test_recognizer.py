"""GestureRecognizer: one sample per gesture, rejection of left-out gestures,
save/load, named configurations."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.recognition.hmm import GaussianMixtureHMM
from workbench.recognition.recognizer import (CONFIGS, FORMAT_VERSION, RECIPES, UNKNOWN,
                                              GestureRecognizer, Prediction, skip_transitions,
                                              trim_still_ends)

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
    # Measured with the default: every left-out performance rejected, 87.5 %
    # of the known ones accepted (these seeds change the path's shape, not only
    # its tilt, size and tempo; the README's numbers). The previous rule
    # ("normalized", 1.2 nats) accepted 67 %, the one before ("own", 2.0 nats)
    # rejected 62 % and accepted all.
    assert np.mean([p.label == UNKNOWN for p in others]) >= 0.95
    assert np.mean([p.accepted for p in known]) >= 0.85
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
    features = recognizer.features([one_sample_vocabulary["push"][0]])
    # the default keeps the gesture's duration: one frame per frame_step samples of its moving part
    moving = trim_still_ends(one_sample_vocabulary["push"][0].trimmed().accel)
    frames = int(np.ceil(moving.shape[0] / recognizer.frame_step))
    assert features.shape == (1, frames, recognizer.pipeline.n_components_)


def test_arrays_and_one_axis():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 60)
    shapes = {"up": t, "down": -t, "bump": np.sin(np.pi * t) - 0.5}
    vocabulary = {k: [v + 0.02 * rng.normal(size=t.size) for _ in range(2)] for k, v in shapes.items()}
    for config in ("default", "paper"):
        recognizer = GestureRecognizer.from_recipe(config).fit(vocabulary)
        for name, shape in shapes.items():
            p = recognizer.predict((shape + 0.02 * rng.normal(size=t.size))[:, None])
            assert p.best_label == name, config


def test_paper_configuration_is_the_papers_recipe(one_sample_vocabulary):
    paper = CONFIGS["paper"]
    assert (paper["n_states"], paper["n_mix"], paper["covariance_type"]) == (3, 3, "full")
    assert paper["topology"] == "ergodic" and paper["templates"] == "class"
    # three gestures are enough to check the recipe's models (six take twice as long)
    vocabulary = {name: one_sample_vocabulary[name] for name in ("swipe_left", "push", "pull")}
    recognizer = GestureRecognizer.from_recipe("paper").fit(vocabulary)
    model = recognizer.models["push"]
    assert model.covars_.shape == (3, 3, recognizer.pipeline.n_components_,
                                   recognizer.pipeline.n_components_)
    assert recognizer.predict(one_sample_vocabulary["push"][0]).best_label == "push"


def test_parameters_in_scikit_learn_style():
    recognizer = GestureRecognizer(n_states=5)
    assert recognizer.n_states == 5 and recognizer.get_params()["n_states"] == 5
    assert GestureRecognizer().get_params() == RECIPES["default"]
    paper = GestureRecognizer.from_recipe("paper", snr=2.0)
    assert paper.snr == 2.0 and paper.recipe == "paper"
    assert paper.get_params() == dict(RECIPES["paper"], snr=2.0)
    assert paper.set_params(n_states=4) is paper and paper.n_states == 4
    clone = GestureRecognizer(**paper.get_params())
    assert clone.get_params() == paper.get_params()
    assert not hasattr(GestureRecognizer, "__getattr__")
    with pytest.raises(TypeError, match="n_state"):
        GestureRecognizer(n_state=5)
    with pytest.raises(ValueError, match="unknown GestureRecognizer parameters"):
        GestureRecognizer().set_params(n_state=5)
    with pytest.raises(ValueError, match="recipe"):
        GestureRecognizer.from_recipe("best")
    with pytest.raises(ValueError, match="max_skip"):
        GestureRecognizer(topology="ergodic", max_skip=1).fit({"a": [np.ones((10, 3))]})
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
    recognizer = GestureRecognizer.from_recipe("size-invariant").fit(vocabulary)
    for name in ("swipe_left", "push"):
        for size in (0.5, 2.0):
            gesture = simulated.simulate_gesture(name, seed=1).trimmed().accel
            scaled = gesture.mean(axis=0) + size * (gesture - gesture.mean(axis=0))
            p = recognizer.predict(scaled)
            assert p.label == name
            assert p.log_likelihoods[name] == pytest.approx(
                recognizer.predict(gesture).log_likelihoods[name], rel=1e-9)


def test_adapt_adds_bounded_templates_and_keeps_the_training_sample(one_sample_vocabulary):
    recognizer = GestureRecognizer(max_templates=3).fit(one_sample_vocabulary)
    first = recognizer.samples_["push"][0].copy()
    with pytest.raises(ValueError, match="cannot adapt 'circle'"):
        recognizer.adapt(simulated.simulate_gesture("circle", seed=2), "circle")
    seen = []
    for seed in (40, 41, 42, 43):
        performance = simulated.simulate_gesture("push", seed=seed)
        assert recognizer.adapt(performance, "push") is recognizer
        seen.append(trim_still_ends(performance.trimmed().accel))  # what the default keeps
        assert len(recognizer.templates_["push"]) == min(1 + len(seen), 3)
    kept = recognizer.samples_["push"]
    # the training sample stays, the oldest adapted ones made room for the latest
    assert np.array_equal(kept[0], first)
    assert [k.shape for k in kept[1:]] == [s.shape for s in seen[-2:]]
    assert all(np.array_equal(a, b) for a, b in zip(kept[1:], seen[-2:]))
    assert len(recognizer.templates_["swipe_left"]) == 1
    assert recognizer.predict(seen[-1]).label == "push"


def test_adapting_with_the_true_label_fixes_a_confusion():
    # two gestures the recogniser confuses at a new size until it has seen one
    vocabulary = {name: [simulated.simulate_gesture(name, seed=1)] for name in KNOWN}
    recognizer = GestureRecognizer().fit(vocabulary)
    tests = [simulated.simulate_gesture("swipe_up", seed=s, size=0.5, speed=0.6) for s in (50, 51)]
    before = recognizer.predict(tests[1]).log_likelihoods["swipe_up"]
    recognizer.adapt(tests[0], "swipe_up")
    after = recognizer.predict(tests[1])
    assert after.log_likelihoods["swipe_up"] > before
    assert after.label == "swipe_up"


def test_adapted_recognizer_saves_and_adapts_again(one_sample_vocabulary, tmp_path):
    recognizer = GestureRecognizer().fit(one_sample_vocabulary)
    recognizer.adapt(simulated.simulate_gesture("pull", seed=60), "pull")
    loaded = GestureRecognizer.load(recognizer.save(tmp_path / "adapted.json"))
    assert len(loaded.templates_["pull"]) == 2 and loaded.n_trained_["pull"] == 1
    loaded.adapt(simulated.simulate_gesture("pull", seed=61), "pull")
    assert len(loaded.templates_["pull"]) == 3


def test_skip_transitions_are_a_left_right_chain_with_jumps():
    start, transmat = skip_transitions(5, 2, 20)
    assert start.tolist() == [1, 0, 0, 0, 0]
    assert np.allclose(transmat.sum(axis=1), 1.0)
    assert np.all(np.tril(transmat, -1) == 0) and np.all(np.triu(transmat, 4) == 0)
    stay = 1 - 5 / 20
    assert transmat[0, 0] == pytest.approx(stay)
    assert transmat[0, 1:4] == pytest.approx((1 - stay) * np.array([4, 2, 1]) / 7)
    assert transmat[3, 4] == pytest.approx(1 - stay) and transmat[4, 4] == 1.0


def test_trim_still_ends_cuts_the_rest_inside_the_press_window():
    rest = np.tile([0.0, 0.0, 1.0], (30, 1))
    movement = np.column_stack([np.sin(np.linspace(0, 2 * np.pi, 40)), np.zeros(40), np.ones(40)])
    gesture = np.concatenate([rest, movement, rest[:20]])
    trimmed = trim_still_ends(gesture)
    first_moving = 30 + int(np.flatnonzero(np.abs(movement[:, 0]) > 0.08)[0])
    last_moving = 30 + int(np.flatnonzero(np.abs(movement[:, 0]) > 0.08)[-1])
    assert np.array_equal(trimmed, gesture[first_moving - 2:last_moving + 3])
    assert np.array_equal(trim_still_ends(rest), rest)     # nothing moves: unchanged
