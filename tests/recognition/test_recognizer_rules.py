"""GestureRecognizer's scores, checks and thresholds against a second
implementation (forward_oracle): a plain log-space Forward pass over each
template's parameters (and over the threshold model's, whose transitions
test_chain_bank pins), with the pose match that test_recognizer_parts checks
against scipy. Also its parameters, checks of settings, training layout,
adaptation and model files, each on small vocabularies."""

from __future__ import annotations

import numpy as np
import pytest

from tests.recognition.forward_oracle import forward_log
from workbench.capture import simulated
from workbench.recognition.chain_bank import threshold_transitions
from workbench.recognition.model_files import ModelFileError
from workbench.recognition.recognizer import (RECIPES, UNKNOWN, GestureRecognizer, match_pose,
                                              skip_transitions, trim_still_ends)

NAMES = ("swipe_left", "push", "circle")


def _score(model, x, end):
    return forward_log(model.startprob_, model.transmat_, model.means_[:, 0], model.covars_[:, 0],
                    x, end)


def _threshold_score(recognizer, x):
    models = [m for label in recognizer.labels_ for m in recognizer.templates_[label]]
    S = sum(m.n_states for m in models)
    means = np.concatenate([m.means_[:, 0] for m in models])
    variances = np.concatenate([m.covars_[:, 0] for m in models])
    return forward_log(np.full(S, 1.0 / S), threshold_transitions(models), means, variances, x)


def _features(recognizer, array):
    """The pipeline's features of a prepared gesture (n, d)."""
    return recognizer.pipeline.transform([array])[0]


def _prepared(recognizer, gesture):
    array = np.asarray(gesture.trimmed().accel if hasattr(gesture, "trimmed") else gesture,
                       dtype=np.float64)
    return trim_still_ends(array) if recognizer.trim else array


def _oracle(recognizer, gesture):
    """What a prediction must hold, worked out here: (scores, T, best label,
    best template, matched features)."""
    end = recognizer.end_state and recognizer.topology == "left-right"
    array = _prepared(recognizer, gesture)
    x = _features(recognizer, array)
    per_template = {label: [_score(m, x, end) for m in recognizer.templates_[label]]
                    for label in recognizer.labels_}
    scores = {label: max(values) for label, values in per_template.items()}
    best = max(recognizer.labels_, key=lambda label: scores[label])
    template = int(np.argmax(per_template[best]))
    sources = recognizer.template_sources_[best][template]
    sample = recognizer.samples_[best][sources[0]]
    matched = _features(recognizer, match_pose(array, sample))
    return scores, x.shape[0], best, template, matched, array


def _vocabulary(names=NAMES, seeds=(1,)):
    return {name: [simulated.simulate_gesture(name, seed=s) for s in seeds] for name in names}


@pytest.fixture(scope="module")
def default_recognizer():
    # two templates for push (one adapted), a slack so that the line is not 0
    recognizer = GestureRecognizer(n_copies=3, rejection_slack=0.25).fit(_vocabulary())
    recognizer.adapt(simulated.simulate_gesture("push", seed=8, size=1.4), "push")
    return recognizer


@pytest.fixture(scope="module")
def probes():
    return [simulated.simulate_gesture(name, seed=seed, size=size, tilt_deg=tilt)
            for name, seed, size, tilt in (("push", 21, 1.3, 10.0), ("swipe_left", 22, 0.8, 0.0),
                                           ("circle", 23, 1.0, -15.0), ("shake", 24, 1.0, 0.0),
                                           ("pull", 25, 1.0, 5.0), ("push", 26, 0.6, 0.0))]


def _check_prediction(recognizer, gesture, p, rule):
    scores, T, best, template, matched, array = _oracle(recognizer, gesture)
    end = recognizer.end_state and recognizer.topology == "left-right"
    assert p.log_likelihoods == pytest.approx(scores, rel=1e-9, abs=1e-7)
    assert p.best_label == best
    assert p.ranking == sorted(recognizer.labels_, key=lambda label: -scores[label])
    assert p.per_frame == pytest.approx(scores[best] / T, rel=1e-9)
    own = _score(recognizer.templates_[best][template], matched, end)
    if rule == "threshold-model":
        check = (own - _threshold_score(recognizer, matched)) / matched.shape[0]
    elif rule == "normalized":
        check = own / matched.shape[0]
    else:
        check = scores[best] / T
    assert p.check == pytest.approx(check, rel=1e-8, abs=1e-9)
    line = recognizer.thresholds_[best]
    assert p.threshold == pytest.approx(line + p.per_frame - check, rel=1e-8, abs=1e-9)
    accepted = check >= line
    assert p.accepted == accepted and p.label == (best if accepted else UNKNOWN)
    return accepted


@pytest.mark.parametrize("many", [False, True])
def test_threshold_model_predictions_against_a_plain_forward(default_recognizer, probes, many):
    recognizer = default_recognizer
    assert recognizer.thresholds_ == {label: -0.25 for label in NAMES}
    # up to 4 gestures go through the one-pass path, more through the batched one
    gestures = probes + probes[:1] if many else probes[:4]
    predictions = recognizer.predict_many(gestures)
    assert len(predictions) == len(gestures)
    verdicts = [_check_prediction(recognizer, g, p, "threshold-model")
                for g, p in zip(gestures, predictions)]
    assert any(verdicts) and not all(verdicts)


def test_the_adapted_template_is_the_one_matched(default_recognizer):
    recognizer = default_recognizer
    adapted = recognizer.samples_["push"][1]
    p = recognizer.predict(adapted)
    assert p.accepted and p.label == "push"
    _, _, best, template, _, _ = _oracle(recognizer, adapted)
    assert (best, template) == ("push", 1)
    _check_prediction(recognizer, adapted, p, "threshold-model")
    # the batched path (more than four gestures) matches the same template
    for many in recognizer.predict_many([adapted] * 5):
        _check_prediction(recognizer, adapted, many, "threshold-model")


def test_a_motionless_gesture_is_never_accepted(default_recognizer):
    still = np.tile([0.0, 0.0, 1.0], (40, 1))
    for p in default_recognizer.predict_many([still]) + default_recognizer.predict_many([still] * 5):
        assert not p.accepted and p.label == UNKNOWN



def test_an_empty_batch_gives_no_predictions(default_recognizer):
    assert default_recognizer.predict_many([]) == []

@pytest.fixture(scope="module")
def two_samples():
    return _vocabulary(("swipe_left", "push"), seeds=(1, 2))


@pytest.mark.parametrize("rule, slack", [("normalized", 0.7), ("own", 1.5)])
def test_own_and_normalized_rules(two_samples, probes, rule, slack):
    recognizer = GestureRecognizer(threshold_rule=rule, rejection_slack=slack, n_copies=2,
                                   n_iter=3).fit(two_samples)
    end = True
    # the threshold: the worst own sample under its gesture's templates, per frame, minus the slack
    for label in recognizer.labels_:
        own = []
        for sample in recognizer.samples_[label]:
            x = _features(recognizer, sample)
            own.append(max(_score(m, x, end) for m in recognizer.templates_[label]) / x.shape[0])
        assert recognizer.thresholds_[label] == pytest.approx(min(own) - slack, rel=1e-9)
    for gestures in (probes[:2], probes + probes[:1]):
        for gesture, p in zip(gestures, recognizer.predict_many(gestures)):
            _check_prediction(recognizer, gesture, p, rule)
    # the scores of every label, best template each, in the order of labels_
    scores = recognizer.score_many(probes[:2])
    for row, gesture in zip(scores, probes[:2]):
        expected, _, _, _, _, _ = _oracle(recognizer, gesture)
        assert row == pytest.approx([expected[label] for label in recognizer.labels_], rel=1e-9)


def test_normalized_scores_of_given_templates(two_samples, probes):
    recognizer = GestureRecognizer(threshold_rule="normalized", n_copies=0, n_iter=2).fit(
        two_samples)
    labels, templates = ["push", "push", "swipe_left"], [1, 0, 1]
    got = recognizer.normalized_scores(probes[:3], labels, templates)
    for gesture, label, template, value in zip(probes[:3], labels, templates, got):
        array = _prepared(recognizer, gesture)
        sample = recognizer.samples_[label][recognizer.template_sources_[label][template][0]]
        x = _features(recognizer, match_pose(array, sample))
        expected = _score(recognizer.templates_[label][template], x, True) / x.shape[0]
        assert value == pytest.approx(expected, rel=1e-9)


def _originals_against(recognizer, label):
    """Per-frame scores of the training originals under ``label``'s templates:
    positives (its own samples, each without its own template when there are
    others) and negatives (every other gesture's samples)."""
    models = recognizer.templates_[label]
    sources = recognizer.template_sources_[label]
    positives, negatives = [], []
    for owner in recognizer.labels_:
        for index, sample in enumerate(recognizer.samples_[owner]):
            x = _features(recognizer, sample)
            values = [_score(m, x, True) / x.shape[0] for m in models]
            if owner != label:
                negatives.append(max(values))
                continue
            use = [t for t, members in enumerate(sources) if index not in members] \
                or range(len(models))
            positives.append(max(values[t] for t in use))
    return positives, negatives


@pytest.mark.parametrize("templates", ["sample", "class"])
def test_calibrated_thresholds_by_hand(two_samples, templates):
    # without copies no fresh stand-ins join: positives and negatives are the originals
    recognizer = GestureRecognizer(threshold_rule="calibrated", n_copies=0, n_iter=3,
                                   templates=templates, rejection=0.3,
                                   rejection_slack=0.4).fit(two_samples)
    for label in recognizer.labels_:
        positives, negatives = _originals_against(recognizer, label)
        worst, best_negative = min(positives), max(negatives)
        expected = min(worst - 0.4, best_negative + 0.3 * (worst - best_negative))
        assert recognizer.thresholds_[label] == pytest.approx(expected, rel=1e-9)


def test_calibrated_thresholds_with_fresh_copies_lie_below_the_originals(two_samples):
    recognizer = GestureRecognizer(threshold_rule="calibrated", n_copies=2, n_iter=2,
                                   rejection=0.5, rejection_slack=0.1).fit(two_samples)
    below = []
    for label in recognizer.labels_:
        # the originals alone bound the line: fresh copies' positives can only lower
        # the worst positive (and with it the point between it and the best negative)
        positives, negatives = _originals_against(recognizer, label)
        worst, best_negative = min(positives), max(negatives)
        bound = min(worst - 0.1, best_negative + 0.5 * (worst - best_negative))
        assert recognizer.thresholds_[label] <= bound + 1e-9
        below.append(recognizer.thresholds_[label] < bound - 1e-6)
    assert any(below)       # the copies, made with seeds the training never used, count


def test_a_single_gesture_has_no_negatives():
    vocabulary = _vocabulary(("push",), seeds=(1, 2))
    recognizer = GestureRecognizer(threshold_rule="calibrated", n_copies=0, n_iter=2,
                                   rejection_slack=0.5).fit(vocabulary)
    models = recognizer.templates_["push"]
    positives = []
    for index, sample in enumerate(recognizer.samples_["push"]):
        x = _features(recognizer, sample)
        positives.append(_score(models[1 - index], x, True) / x.shape[0])
    assert recognizer.thresholds_["push"] == pytest.approx(min(positives) - 0.5, rel=1e-9)


# ---------------------------------------------------------------- training
def test_templates_per_sample_or_per_class(two_samples):
    per_sample = GestureRecognizer(n_copies=0, n_iter=2).fit(two_samples)
    assert per_sample.template_sources_ == {"push": [[0], [1]], "swipe_left": [[0], [1]]}
    assert per_sample.n_trained_ == {"push": 2, "swipe_left": 2}
    assert all(len(models) == 2 for models in per_sample.templates_.values())
    per_class = GestureRecognizer(n_copies=0, n_iter=2, threshold_rule="own",
                                  templates="class").fit(two_samples)
    assert per_class.template_sources_ == {"push": [[0, 1]], "swipe_left": [[0, 1]]}
    assert all(len(models) == 1 for models in per_class.templates_.values())
    # the class model is trained on both samples: each of them scores better under
    # it than under the other gesture's
    for label, other in (("push", "swipe_left"), ("swipe_left", "push")):
        for sample in per_class.samples_[label]:
            x = _features(per_class, sample)
            assert _score(per_class.templates_[label][0], x, True) > \
                _score(per_class.templates_[other][0], x, True)


def test_states_follow_the_sample_duration():
    rng = np.random.default_rng(2)
    long_sample = np.cumsum(rng.normal(size=(60, 3)), axis=0) * 0.05
    short_sample = long_sample[:17]
    vocabulary = {"long": [long_sample], "short": [short_sample]}
    recognizer = GestureRecognizer(n_copies=0, n_iter=1, trim=False, states_per_frame=0.3)
    recognizer.fit(vocabulary)
    # frame_step 2: 30 and 9 frames; 0.3 states a frame: 9 and round(2.7) = 3 states
    assert recognizer.templates_["long"][0].n_states == 9
    assert recognizer.templates_["short"][0].n_states == 3
    few = GestureRecognizer(n_copies=0, n_iter=1, trim=False, states_per_frame=0.05)
    assert few.fit(vocabulary).templates_["short"][0].n_states == 2          # at least 2
    fixed = GestureRecognizer(n_copies=0, n_iter=1, trim=False, states_per_frame=None,
                              n_states=5).fit(vocabulary)
    assert {m.n_states for ms in fixed.templates_.values() for m in ms} == {5}


def test_skip_chains_keep_their_zeros_and_the_floor_holds():
    rng = np.random.default_rng(3)
    sample = np.cumsum(rng.normal(size=(80, 3)), axis=0) * 0.05
    for skip in (0, 1, 3):
        recognizer = GestureRecognizer(n_copies=2, n_iter=3, trim=False, max_skip=skip,
                                       min_covar=0.05).fit({"a": [sample]})
        model = recognizer.templates_["a"][0]
        S = model.n_states
        assert S == 20
        assert model.startprob_.tolist() == [1.0] + [0.0] * (S - 1)
        assert np.all(np.tril(model.transmat_, -1) == 0)
        assert np.all(np.triu(model.transmat_, skip + 2) == 0)
        if skip:
            assert np.all(np.diag(model.transmat_, skip + 1) > 0)
            # skip_transitions' start, re-estimated by EM but never a new nonzero
            _, start = skip_transitions(S, skip, 40)
            assert np.array_equal(start > 0, model.transmat_ > 0)
        assert model.covars_.min() >= 0.05 - 1e-12


def test_the_noise_floor_follows_the_sample_variance():
    rng = np.random.default_rng(4)
    sample = np.cumsum(rng.normal(size=(80, 3)), axis=0) * 0.2
    recognizer = GestureRecognizer(n_copies=2, n_iter=3, trim=False, variance_floor="noise",
                                   snr=2.0, min_covar=1e-3).fit({"a": [sample]})
    x = _features(recognizer, sample)
    floor = np.maximum(x.var(axis=0) / 2.0, 1e-3)
    model = recognizer.templates_["a"][0]
    assert np.all(model.covars_ >= floor - 1e-12)
    assert np.any(np.isclose(model.covars_, floor, rtol=1e-12))
    # full covariances: the mean diagonal is lifted to the floor
    full = GestureRecognizer.from_recipe("paper", n_copies=2, n_iter=3, variance_floor="noise",
                                         snr=2.0).fit({"a": [sample]})
    model = full.templates_["a"][0]
    xf = _features(full, sample)
    floor = np.maximum(xf.var(axis=0) / 2.0, float(full.min_covar))
    diagonal = np.diagonal(model.covars_, axis1=-2, axis2=-1).mean(axis=(0, 1))
    assert np.all(diagonal >= floor - 1e-9)


def test_training_reads_arrays_stacks_and_groups():
    rng = np.random.default_rng(5)
    stack = np.cumsum(rng.normal(size=(2, 40, 3)), axis=1) * 0.05

    class Vocabulary(dict):
        groups = {"a": "arm", "b": "", "c": "leg"}

    vocabulary = Vocabulary(a=stack, b=stack[0] + 1.0)
    recognizer = GestureRecognizer(n_copies=0, n_iter=1, trim=False).fit(vocabulary)
    assert recognizer.n_trained_ == {"a": 2, "b": 1}
    assert np.array_equal(recognizer.samples_["a"][1], stack[1])
    assert np.array_equal(recognizer.samples_["b"][0], stack[0] + 1.0)
    assert recognizer.groups == {"a": "arm"}          # empty group and unknown label dropped
    with pytest.raises(ValueError, match="gesture 'a' has no samples"):
        GestureRecognizer().fit({"a": []})
    with pytest.raises(ValueError, match="gesture 'a', sample 1: it is empty"):
        GestureRecognizer().fit({"a": [stack[0], np.zeros((0, 3))]})
    with pytest.raises(ValueError, match="same name once written as text"):
        GestureRecognizer().fit({1: [stack[0]], "1": [stack[1]]})
    with pytest.raises(ValueError, match="empty"):
        GestureRecognizer().fit([("a", stack[0])])


def test_components_are_clipped_to_the_features():
    rng = np.random.default_rng(6)
    sample = np.cumsum(rng.normal(size=(40, 3)), axis=0) * 0.05
    clipped = GestureRecognizer(n_copies=0, n_iter=1, trim=False, n_components=10)
    assert clipped.fit({"a": [sample]}).pipeline.n_components_ == 3
    doubled = GestureRecognizer(n_copies=0, n_iter=1, trim=False, n_components=5,
                                derivatives=True, standardize=True)
    assert doubled.fit({"a": [sample]}).pipeline.n_components_ == 5
    two = GestureRecognizer(n_copies=0, n_iter=1, trim=False, n_components=2)
    assert two.fit({"a": [sample]}).pipeline.n_components_ == 2


def test_the_iteration_callback_names_each_gesture_once_per_iteration(two_samples):
    calls = []
    GestureRecognizer(n_copies=0, n_iter=3, tol=-np.inf).fit(
        two_samples, on_iteration=lambda label, i, ll: calls.append((label, i)))
    # the first template of each gesture only
    assert sorted(calls) == [(label, i) for label in ("push", "swipe_left") for i in range(3)] \
        or sorted(calls) == [(label, i) for label in ("push", "swipe_left") for i in (1, 2, 3)]


def test_copies_join_the_training(two_samples):
    without = GestureRecognizer(n_copies=0, n_iter=2).fit(two_samples)
    with_copies = GestureRecognizer(n_copies=2, n_iter=2).fit(two_samples)
    # the copies change what EM sees: the templates differ
    assert not np.allclose(without.templates_["push"][0].means_,
                           with_copies.templates_["push"][0].means_)
    in_features = GestureRecognizer(n_copies=2, n_iter=2, augment_space="features",
                                    rotation=0.0).fit(two_samples)
    assert not np.allclose(in_features.templates_["push"][0].means_,
                           with_copies.templates_["push"][0].means_)


# ---------------------------------------------------------------- adaptation
def test_adapting_a_class_model_retrains_it_on_every_kept_sample(two_samples):
    recognizer = GestureRecognizer(n_copies=0, n_iter=2, threshold_rule="own", rejection_slack=0.3,
                                   templates="class", max_templates=3).fit(two_samples)
    before = recognizer.templates_["push"][0].means_.copy()
    recognizer.adapt(simulated.simulate_gesture("push", seed=9), "push")
    assert len(recognizer.samples_["push"]) == 3
    assert recognizer.template_sources_["push"] == [[0, 1, 2]]
    assert len(recognizer.templates_["push"]) == 1
    assert len(recognizer.template_histories_["push"]) == 1
    after = recognizer.templates_["push"][0].means_
    assert after.shape != before.shape or not np.allclose(after, before)
    # the thresholds follow the new model
    own = []
    for sample in recognizer.samples_["push"]:
        x = _features(recognizer, sample)
        own.append(_score(recognizer.templates_["push"][0], x, True) / x.shape[0])
    assert recognizer.thresholds_["push"] == pytest.approx(min(own) - 0.3, rel=1e-9)


def test_adapt_refuses_what_it_cannot_use(two_samples):
    recognizer = GestureRecognizer(n_copies=0, n_iter=1, max_templates=1).fit(two_samples)
    with pytest.raises(ValueError, match=r"cannot adapt 'circle': the recogniser knows "
                                         r"push, swipe_left \(train it"):
        recognizer.adapt(np.ones((30, 3)), "circle")
    with pytest.raises(ValueError, match="empty performance"):
        recognizer.adapt(np.zeros((0, 3)), "push")
    with pytest.raises(ValueError, match="has 2 axes, the gesture 3"):
        recognizer.adapt(np.ones((30, 2)), "push")
    # no room beside the two training samples: nothing changes
    models = list(recognizer.templates_["push"])
    assert recognizer.adapt(simulated.simulate_gesture("push", seed=9), "push") is recognizer
    assert recognizer.templates_["push"] == models and len(recognizer.samples_["push"]) == 2
    with pytest.raises(ValueError, match="not fitted"):
        GestureRecognizer().adapt(np.ones((30, 3)), "push")


def test_adapted_templates_replace_the_oldest_and_keep_their_histories(two_samples):
    recognizer = GestureRecognizer(n_copies=0, n_iter=2, max_templates=3).fit(two_samples)
    first = [simulated.simulate_gesture("push", seed=s) for s in (11, 12)]
    recognizer.adapt(first[0], "push")
    recognizer.adapt(first[1], "push")
    kept = recognizer.samples_["push"]
    assert len(kept) == 3 and np.array_equal(kept[2], trim_still_ends(first[1].trimmed().accel))
    assert len(recognizer.templates_["push"]) == 3
    assert len(recognizer.template_histories_["push"]) == 3
    assert recognizer.template_sources_["push"] == [[0], [1], [2]]
    # the adapted template is trained on its own sample: it scores it best
    x = _features(recognizer, kept[2])
    values = [_score(m, x, True) for m in recognizer.templates_["push"]]
    assert int(np.argmax(values)) == 2
    assert recognizer.templates_["swipe_left"][0] is not recognizer.templates_["push"][0]


# ---------------------------------------------------------------- parameters
def test_every_parameter_is_kept_as_given():
    given = dict(n_states=7, n_mix=2, covariance_type="full", topology="ergodic", max_skip=0,
                 end_state=False, n_iter=9, tol=0.5, min_covar=0.2, variance_floor="noise",
                 n_frames=33, frame_step=3, states_per_frame=0.25, n_components=4,
                 standardize=True, normalize="rms", derivatives=True, trim=False, n_copies=4,
                 snr=3.0, noise="uniform", time_warp=0.1, rotation=5.0, amplitude=0.3,
                 augment_space="features", templates="class", max_templates=4,
                 threshold_rule="calibrated", rejection=0.7, rejection_slack=1.1,
                 random_state=12)
    assert set(given) == set(RECIPES["default"])
    recognizer = GestureRecognizer(**given)
    assert recognizer.get_params() == given
    assert recognizer.settings == given
    assert recognizer.recipe is None and recognizer.groups == {}
    assert repr(GestureRecognizer()) == "GestureRecognizer()"
    assert repr(GestureRecognizer(n_states=5, topology="ergodic")) == \
        "GestureRecognizer(n_states=5, topology='ergodic')"
    assert GestureRecognizer.from_recipe().recipe == "default"
    assert GestureRecognizer.from_recipe("size-invariant").normalize == "rms"


@pytest.mark.parametrize("params, message", [
    (dict(augment_space="pixels"), "augment_space must be 'raw' or 'features', got 'pixels'"),
    (dict(augment_space="features", rotation=5.0), "needs augment_space='raw'"),
    (dict(templates="all"), "templates must be one of"),
    (dict(variance_floor="none"), "variance_floor must be one of"),
    (dict(max_skip=-1), "max_skip must be >= 0"),
    (dict(threshold_rule="best"), "threshold_rule must be one of"),
    (dict(covariance_type="full"), "threshold_rule='threshold-model' needs"),
    (dict(n_mix=2), "threshold_rule='threshold-model' needs"),
    (dict(templates="class"), "threshold_rule='threshold-model' needs"),
    (dict(topology="ergodic", max_skip=0), "threshold_rule='threshold-model' needs"),
    (dict(max_templates=0), "max_templates must be >= 1, got 0"),
])
def test_settings_are_checked_when_fitting(params, message):
    with pytest.raises(ValueError) as caught:
        GestureRecognizer(**params).fit({"a": [np.ones((10, 3))]})
    assert message in str(caught.value)


def test_valid_settings_pass_the_checks():
    rng = np.random.default_rng(7)
    sample = np.cumsum(rng.normal(size=(30, 3)), axis=0) * 0.05
    for params in (dict(augment_space="features", rotation=0.0), dict(max_skip=0),
                   dict(max_templates=1), dict(threshold_rule="own", templates="class")):
        GestureRecognizer(n_copies=0, n_iter=1, **params).fit({"a": [sample]})


# ---------------------------------------------------------------- files
def test_a_loaded_recognizer_has_every_part_back(default_recognizer, tmp_path):
    original = default_recognizer
    original.groups = {"push": "arm"}
    try:
        loaded = GestureRecognizer.load(original.save(tmp_path / "model.json"))
    finally:
        original.groups = {}
    assert loaded.recipe is None and loaded.groups == {"push": "arm"}
    assert loaded.n_trained_ == {"circle": 1, "push": 1, "swipe_left": 1}
    assert loaded.thresholds_ == original.thresholds_
    assert loaded.template_sources_ == original.template_sources_ == {
        "circle": [[0]], "push": [[0], [1]], "swipe_left": [[0]]}
    for label in NAMES:
        assert len(loaded.samples_[label]) == len(original.samples_[label])
        for a, b in zip(loaded.samples_[label], original.samples_[label]):
            assert a.dtype == np.float64 and a.shape == b.shape and np.array_equal(a, b)
        assert loaded.template_histories_[label] == original.template_histories_[label]
        for a, b in zip(loaded.templates_[label], original.templates_[label]):
            assert a.topology == b.topology == "left-right" and a.min_covar == b.min_covar
            assert a.n_iter == original.n_iter
            for name in ("startprob_", "transmat_", "weights_", "means_", "covars_"):
                assert np.array_equal(getattr(a, name), getattr(b, name))
    one_axis = GestureRecognizer(n_copies=0, n_iter=1, trim=False).fit(
        {"a": [np.sin(np.linspace(0, 3, 30))]})
    back = GestureRecognizer.load(one_axis.save(tmp_path / "one.npz"))
    assert back.samples_["a"][0].shape == (30, 1)
    recipe = GestureRecognizer.from_recipe("resampled", n_copies=0, n_iter=1).fit(
        {"a": [np.sin(np.linspace(0, 3, 30))]})
    assert GestureRecognizer.load(recipe.save(tmp_path / "r.json")).recipe == "resampled"


def test_bad_settings_in_a_file_name_the_field(default_recognizer, tmp_path):
    import json

    path = default_recognizer.save(tmp_path / "model.json")
    bad = tmp_path / "bad.json"

    def refused(change) -> str:
        state = json.loads(path.read_text())
        change(state["settings"])
        bad.write_text(json.dumps(state))
        with pytest.raises(ModelFileError) as caught:
            GestureRecognizer.load(bad)
        return str(caught.value)

    assert refused(lambda s: s.update(colour=1)) == f"{bad}: settings: unknown field 'colour'"
    # a long name is cut to its first 40 characters
    assert refused(lambda s: s.update({"n" * 50: 1})) == \
        f"{bad}: settings: unknown field {'n' * 40!r}"
    assert refused(lambda s: s.update(n_frames=40)) == \
        f"{bad}: settings.n_frames: differs from pipeline.n_frames"
    assert refused(lambda s: s.update(max_templates=0)).startswith(
        f"{bad}: max_templates must be >= 1")


def test_a_file_names_its_recipe_or_custom(tmp_path):
    import json

    sample = [np.sin(np.linspace(0, 3, 30))]
    custom = GestureRecognizer(n_copies=0, n_iter=1).fit({"a": sample})
    state = json.loads(custom.save(tmp_path / "custom.json").read_text())
    assert state["config"] == "custom"
    named = GestureRecognizer.from_recipe("resampled", n_copies=0, n_iter=1).fit({"a": sample})
    assert json.loads(named.save(tmp_path / "named.json").read_text())["config"] == "resampled"


@pytest.mark.parametrize("count", [2, 5])
def test_normalized_rule_with_ergodic_templates(two_samples, probes, count):
    # ergodic templates do not chain: one recognition scores them padded to one
    # size, and the check by the best template alone
    recognizer = GestureRecognizer(threshold_rule="normalized", topology="ergodic", max_skip=0,
                                   states_per_frame=None, n_states=4, n_copies=0, n_iter=2,
                                   rejection_slack=0.5).fit(two_samples)
    assert recognizer._chain() is None
    gestures = (probes + probes)[:count]
    for gesture, p in zip(gestures, recognizer.predict_many(gestures)):
        _check_prediction(recognizer, gesture, p, "normalized")


def test_the_hmm_settings_reach_every_template():
    rng = np.random.default_rng(9)
    sample = np.cumsum(rng.normal(size=(60, 3)), axis=0) * 0.1
    sample[:, 2] = 1.0                                    # one axis never moves
    # min_covar: the still axis's variance is the floor itself
    floored = GestureRecognizer(n_copies=0, n_iter=2, trim=False, min_covar=0.3).fit(
        {"a": [sample]})
    assert floored.templates_["a"][0].covars_[..., 2] == pytest.approx(0.3)
    # tol: a huge tolerance stops EM after its first gain
    quick = GestureRecognizer(n_copies=0, n_iter=6, trim=False, tol=1e12).fit({"a": [sample]})
    assert len(quick.training_history["a"]) < 6
    # ergodic templates keep backward transitions (no skip chain is forced on them)
    ergodic = GestureRecognizer(n_copies=0, n_iter=2, trim=False, topology="ergodic", max_skip=0,
                                threshold_rule="own", states_per_frame=None, n_states=4).fit(
        {"a": [sample]})
    assert np.any(np.tril(ergodic.templates_["a"][0].transmat_, -1) > 0)
    # the same settings train the same templates
    again = GestureRecognizer(n_copies=2, n_iter=2).fit({"a": [sample]})
    twice = GestureRecognizer(n_copies=2, n_iter=2).fit({"a": [sample]})
    assert np.array_equal(again.templates_["a"][0].means_, twice.templates_["a"][0].means_)
