"""GestureRecognizer at its edges, each against a second computation written here or
an invariant: the seeds of adapted templates (each adaptation trained like a
training sample, with a seed of its own), model files that lack a setting or hold
a huge one, the scoring paths of templates that do not chain (full covariances,
velocities, more training samples than one batch) and of the very last template,
tied scores, the stillness rule at its bound, and readings stored as float32."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import multivariate_normal

from workbench.recognition.model_files import ModelFileError
from workbench.recognition.recognizer import (GestureRecognizer, is_motionless, match_pose,
                                              match_poses, pose_maps, pose_of)


def _walk(seed, n=40):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(size=(n, 3)), axis=0) * 0.05 + np.array([0.0, 0.0, 1.0])


def _same_template(a, b):
    return all(np.array_equal(getattr(a, name), getattr(b, name))
               for name in ("startprob_", "transmat_", "weights_", "means_", "covars_"))


# ---------------------------------------------------------------- adaptation seeds
def test_an_adapted_template_is_trained_like_a_sample_with_its_own_seed():
    # Adapting gesture c (its index among the sorted labels) for the k-th time
    # trains like fit trains template 0 of gesture c, seeded random_state +
    # 1000 c + 500 + k. A second recogniser fit with random_state R + 500 + k
    # on the same vocabulary trains template 0 of c with exactly that seed, from
    # the same originals (so the same feature pipeline); adapting with c's own
    # training sample must give its template bit for bit.
    vocabulary = {"a": [_walk(1)], "b": [_walk(2)]}
    R = 3
    settings = dict(n_copies=2, n_iter=2, trim=False)
    recognizer = GestureRecognizer(random_state=R, **settings).fit(vocabulary)
    sample = vocabulary["b"][0]
    recognizer.adapt(sample, "b")
    recognizer.adapt(sample, "b")
    adapted = recognizer.templates_["b"][1:]
    assert len(adapted) == 2
    for k, template in enumerate(adapted, start=1):
        reference = GestureRecognizer(random_state=R + 500 + k, **settings).fit(vocabulary)
        assert _same_template(template, reference.templates_["b"][0])
    # every adaptation gets fresh copies: the two templates of one performance differ
    assert not np.array_equal(adapted[0].means_, adapted[1].means_)
    # fitting again starts the count again
    recognizer.fit(vocabulary).adapt(sample, "b")
    assert _same_template(recognizer.templates_["b"][1], adapted[0])


# ---------------------------------------------------------------- model files
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    recognizer = GestureRecognizer(n_copies=0, n_iter=1, trim=False).fit({"a": [_walk(4)]})
    return recognizer.save(tmp_path_factory.mktemp("model") / "model.json")


@pytest.mark.parametrize("field", ["rejection", "n_copies", "random_state"])
def test_a_file_without_a_setting_names_it(saved, tmp_path, field):
    state = json.loads(saved.read_text())
    del state["settings"][field]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(state))
    with pytest.raises(ModelFileError) as caught:
        GestureRecognizer.load(bad)
    assert str(caught.value) == f"{bad}: settings: missing field {field!r}"


def test_a_long_message_about_a_file_is_cut_to_200_characters(saved, tmp_path):
    # a setting's value is not bounded: the message that quotes it is cut
    state = json.loads(saved.read_text())
    state["settings"]["max_skip"] = -10 ** 250
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(state))
    with pytest.raises(ModelFileError) as caught:
        GestureRecognizer.load(bad)
    text = str(caught.value)
    assert text.startswith(f"{bad}: max_skip must be >= 0 and needs topology='left-right', "
                           f"got -1000")
    assert len(text) == len(f"{bad}: ") + 200


# ---------------------------------------------------------------- other scoring paths
def _mixture_forward(model, x, end):
    """log P(x | model) for x (T, d): log-space Forward over Gaussian mixtures
    (scipy's densities, full or diagonal covariances)."""
    S, M, d = model.means_.shape
    log_b = np.empty((len(x), S))
    for i in range(S):
        parts = []
        for m in range(M):
            cov = model.covars_[i, m] if model.covariance_type == "full" \
                else np.diag(model.covars_[i, m])
            parts.append(np.log(model.weights_[i, m])
                         + multivariate_normal(model.means_[i, m], cov).logpdf(x).reshape(-1))
        log_b[:, i] = logsumexp(parts, axis=0)
    with np.errstate(divide="ignore"):
        log_a, log_pi = np.log(model.transmat_), np.log(model.startprob_)
    alpha = log_pi + log_b[0]
    for t in range(1, len(x)):
        alpha = logsumexp(alpha[:, None] + log_a, axis=0) + log_b[t]
    return float(alpha[-1]) if end else float(logsumexp(alpha))


def _expected(recognizer, array):
    """(scores by label, best label, per-frame check) of a prepared gesture
    under the "normalized" rule, worked out with _mixture_forward."""
    end = bool(recognizer.end_state) and recognizer.topology == "left-right"
    x = recognizer.pipeline.transform([array])[0]
    per_template = {label: [_mixture_forward(m, x, end) for m in recognizer.templates_[label]]
                    for label in recognizer.labels_}
    scores = {label: max(values) for label, values in per_template.items()}
    best = max(recognizer.labels_, key=scores.get)
    template = int(np.argmax(per_template[best]))
    sample = recognizer.samples_[best][recognizer.template_sources_[best][template][0]]
    matched = recognizer.pipeline.transform([match_pose(array, sample)])[0]
    check = _mixture_forward(recognizer.templates_[best][template], matched, end) / len(matched)
    return scores, best, template, x.shape[0], check


def _assert_prediction(recognizer, array, p):
    scores, best, _, T, check = _expected(recognizer, array)
    assert p.log_likelihoods == pytest.approx(scores, rel=1e-8)
    assert p.best_label == best
    assert p.per_frame == pytest.approx(scores[best] / T, rel=1e-8)
    assert p.check == pytest.approx(check, rel=1e-8)
    assert p.accepted == (check >= recognizer.thresholds_[best])


def _tilted(array, degrees):
    angle = np.radians(degrees)
    turn = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(angle), -np.sin(angle)],
                     [0.0, np.sin(angle), np.cos(angle)]])
    return array @ turn.T


def test_full_covariance_chains_with_velocities_and_more_samples_than_a_batch():
    # Full covariances do not chain: one recognition scores every template
    # padded to one size, ending in the last state, and the check by the best
    # template alone. Five training samples: the calibration scores them as
    # a large batch, so the one-size templates are first made for the recognition.
    # Velocities as features: the check matches the samples, not the frames.
    vocabulary = {"a": [_walk(s) for s in (11, 12, 13)], "b": [_walk(s) for s in (14, 15)]}
    recognizer = GestureRecognizer(covariance_type="full", threshold_rule="normalized",
                                   derivatives=True, n_copies=0, n_iter=2, trim=False,
                                   rejection_slack=0.5).fit(vocabulary)
    assert recognizer._chain() is None
    probes = [_tilted(_walk(12), 20.0) * 1.2, _walk(16)]
    for array, p in zip(probes, recognizer.predict_many(probes)):
        _assert_prediction(recognizer, array, p)


def test_the_check_by_the_last_template_of_the_last_gesture():
    # chained templates: the check scores the best template alone, here the
    # very last one (its own sample, tilted)
    vocabulary = {"a": [_walk(21)], "b": [_walk(22), _walk(23)]}
    recognizer = GestureRecognizer(threshold_rule="normalized", n_copies=0, n_iter=2,
                                   trim=False).fit(vocabulary)
    assert recognizer._chain() is not None
    probe = _tilted(_walk(23), 15.0)
    _, best, template, _, _ = _expected(recognizer, probe)
    assert (best, template) == ("b", 1)
    _assert_prediction(recognizer, probe, recognizer.predict(probe))


# ---------------------------------------------------------------- ties
@pytest.mark.parametrize("count", [1, 5])
def test_tied_scores_rank_in_the_order_of_the_labels(count):
    # two samples under four names each, no copies: the names of one sample have
    # identical templates, so they tie; the ranking keeps the labels' order within
    # each tie (one gesture and five take different paths)
    first, second = _walk(5), _walk(6)
    vocabulary = {name: [first if name in "aceg" else second] for name in "hgfedcba"}
    recognizer = GestureRecognizer(n_copies=0, n_iter=2, trim=False).fit(vocabulary)
    for p in recognizer.predict_many([first] * count):
        scores = p.log_likelihoods
        assert len({scores[name] for name in "aceg"}) == 1
        assert len({scores[name] for name in "bdfh"}) == 1
        assert scores["a"] > scores["b"]
        assert p.best_label == "a" and p.label == "a"
        assert p.ranking == list("acegbdfh")


# ---------------------------------------------------------------- stillness
def test_a_spread_equal_to_the_allowance_is_still():
    # "constant to within 1e-6 of its size": a spread of exactly
    # 1e-6 (1 + max |value|) is still; the smallest float above it is not
    # readings 0 and -s: spread s, largest size s; s = 1e-6 (1 + s) has a
    # solution in floats, found by iterating the map
    s = 1e-6
    for _ in range(20):
        s = 1e-6 * (1.0 + s)
    assert 1e-6 * (1.0 + s) == s
    assert is_motionless(np.array([[0.0], [-s], [0.0]]))
    assert not is_motionless(np.array([[0.0], [np.nextafter(-s, -1.0)], [0.0]]))

def test_the_allowance_is_per_axis():
    # an axis at rest near 0 g may not borrow the allowance of an axis at 100
    gesture = np.zeros((6, 2))
    gesture[:, 1] = 100.0
    gesture[3, 0] = 5e-6                                    # above 1e-6 (1 + 5e-6)
    assert not is_motionless(gesture)
    gesture[3, 0] = 5e-7
    assert is_motionless(gesture)


# ---------------------------------------------------------------- float32 readings
def test_float32_readings_give_the_float64_pose():
    # a pose depends on the values, not on how they are stored: float32 readings
    # (exact in float64) give what their float64 copies give, to the last bits
    rng = np.random.default_rng(8)
    gesture = (rng.normal(size=(50, 3)) * 0.3 + [0.1, 0.2, 0.95]).astype(np.float32)
    means = np.array([[0.0, 0.3, 0.9], [0.2, -0.1, 1.0]], dtype=np.float32)
    sizes = np.array([0.37, 0.81], dtype=np.float32)
    wide = gesture.astype(np.float64)
    mean, size = pose_of(gesture)
    mean64, size64 = pose_of(wide)
    assert mean.dtype == np.float64 and np.asarray(size).dtype == np.float64
    assert np.allclose(mean, mean64, rtol=1e-14, atol=0) and size == pytest.approx(size64, rel=1e-14)
    # the maps themselves, of a float32 gesture
    maps = pose_maps(gesture, means.astype(np.float64), sizes.astype(np.float64))(wide)
    wide_maps = pose_maps(wide, means.astype(np.float64), sizes.astype(np.float64))(wide)
    assert np.allclose(maps, wide_maps, rtol=1e-13, atol=1e-14)
    # K = 2 samples: the rotations of every sample at once
    for got in (match_poses(gesture, means, sizes), match_poses(wide, means, sizes),
                match_poses(gesture, means.astype(np.float64), sizes.astype(np.float64))):
        expected = match_poses(wide, means.astype(np.float64), sizes.astype(np.float64))
        assert got.dtype == np.float64
        assert np.allclose(got, expected, rtol=1e-13, atol=1e-14)


# ---------------------------------------------------------------- training starts
def test_a_plain_left_right_template_starts_from_the_mean_length():
    # max_skip 0: EM's own left-right start, whose stay probability is
    # 1 - S / (the mean length of the sequences), here (20 + 21) / 2 frames, and S =
    # round(0.5 x round(20.5)) = 10 states (n_iter 0: the start itself is kept)
    vocabulary = {"a": [_walk(1, 40), _walk(2, 42)]}
    recognizer = GestureRecognizer(n_copies=0, n_iter=0, max_skip=0, trim=False,
                                   templates="class", threshold_rule="own").fit(vocabulary)
    assert [f.shape[0] for f in recognizer.pipeline.transform(recognizer.samples_["a"])] == [20, 21]
    model = recognizer.templates_["a"][0]
    assert model.n_states == 10
    stay = 1.0 - 10 / 20.5
    expected = np.diag(np.full(10, stay)) + np.diag(np.full(9, 1.0 - stay), 1)
    expected[-1, -1] = 1.0
    assert np.allclose(model.transmat_, expected, rtol=0, atol=1e-15)


def test_the_seed_reaches_the_mixtures_of_a_still_gesture():
    # the frames of a still gesture are all the same: the two components of its
    # states start apart only by a seeded jitter, so the same seed gives the same
    # template and another seed another one
    still = np.tile([0.0, 0.0, 1.0], (30, 1))
    vocabulary = {"moving": [_walk(3, 30)], "still": [still]}

    def means(seed):
        return GestureRecognizer(n_mix=2, n_copies=0, n_iter=0, trim=False, threshold_rule="own",
                                 random_state=seed).fit(vocabulary).templates_["still"][0].means_

    first = means(4)
    assert not np.array_equal(first[:, 0], first[:, 1])
    assert np.array_equal(first, means(4))
    assert not np.array_equal(first, means(5))


def test_one_copy_joins_the_training():
    vocabulary = {"a": [_walk(6)]}
    none = GestureRecognizer(n_copies=0, n_iter=2, trim=False).fit(vocabulary)
    one = GestureRecognizer(n_copies=1, n_iter=2, trim=False).fit(vocabulary)
    assert not np.allclose(none.templates_["a"][0].means_, one.templates_["a"][0].means_)


@pytest.mark.parametrize("space, noise, rotation", [("raw", "uniform", 10.0),
                                                    ("features", "gaussian", 0.0),
                                                    ("raw", "none", 0.0)])
def test_copies_are_made_in_the_space_asked_for(space, noise, rotation):
    # "raw": noise on the readings, then the features; "features": noise on the
    # sample's feature sequence (augment's own copies, with the seed given)
    from workbench.recognition.augment import augment

    sample = _walk(7)
    recognizer = GestureRecognizer(n_copies=3, n_iter=1, trim=False, rotation=rotation, snr=4.0,
                                   time_warp=0.2, amplitude=0.1, augment_space=space,
                                   noise=noise, derivatives=True).fit({"a": [sample]})
    features = recognizer.pipeline.transform([sample])[0]
    settings = dict(kind=noise, seed=11, time_warp_strength=0.2, rotation_deg=rotation,
                    amplitude=0.1)
    if space == "features":
        expected = augment(features, 3, 4.0, **settings)
    else:
        expected = recognizer.pipeline.transform(list(augment(sample, 3, 4.0, **settings)))
    got = recognizer._copies(sample, 11)
    assert len(got) == 3
    for a, b in zip(got, expected):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("axes, turned", [(1, 0.0), (2, 10.0)])
def test_copies_of_fewer_axes(axes, turned):
    # a rotation turns two axes in their plane; one axis is left as it is
    from workbench.recognition.augment import augment

    t = np.linspace(0.0, 3.0, 40)
    sample = np.column_stack([np.sin(t), np.cos(2 * t)])[:, :axes]
    recognizer = GestureRecognizer(n_copies=2, n_iter=1, trim=False, rotation=10.0,
                                   time_warp=0.0, amplitude=0.0).fit({"a": [sample]})
    expected = recognizer.pipeline.transform(list(augment(sample, 2, 4.0, seed=3,
                                                          rotation_deg=turned)))
    for a, b in zip(recognizer._copies(sample, 3), expected):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12)


def test_a_template_is_the_hmm_of_its_sample_and_its_copies():
    # template t of gesture c: an HMM seeded random_state + 1000 c + t, trained on
    # the sample's features and its copies, the m-th sample's seeded with that
    # seed x 7919 + m (built here from GaussianMixtureHMM and augment)
    from workbench.recognition.augment import augment
    from workbench.recognition.hmm import GaussianMixtureHMM

    vocabulary = {"a": [_walk(31)], "b": [_walk(32), _walk(33)]}
    settings = dict(n_copies=2, n_iter=3, max_skip=0, trim=False, snr=4.0, time_warp=0.3,
                    rotation=10.0, amplitude=0.2, random_state=7)
    recognizer = GestureRecognizer(**settings).fit(vocabulary)
    pipeline = recognizer.pipeline
    seed = 7 + 1000 * 1 + 1                                # gesture "b", its second template
    sample = vocabulary["b"][1]
    copies = augment(sample, 2, 4.0, seed=seed * 7919 + 0, time_warp_strength=0.3,
                     rotation_deg=10.0, amplitude=0.2)
    features = [pipeline.transform([sample])[0]] + list(pipeline.transform(list(copies)))
    T = features[0].shape[0]
    model = GaussianMixtureHMM(max(2, round(0.5 * T)), 1, "diag", n_iter=3, tol=1e-2,
                               topology="left-right", min_covar=0.1,
                               random_state=seed).fit(features)
    assert _same_template(recognizer.templates_["b"][1], model)


@pytest.mark.parametrize("recipe", ["default", "paper"])
def test_the_noise_floor_lifts_what_em_learnt(recipe):
    # EM runs the same with either floor; "noise" then lifts the variances to
    # var(feature over the sample) / snr (diagonal: each variance; full: the
    # state-and-component mean of each diagonal entry, by adding to the diagonal)
    sample = _walk(41, 60) * 3.0
    settings = dict(n_copies=2, n_iter=2, snr=2.0, min_covar=1e-3, trim=False)
    fixed = GestureRecognizer.from_recipe(recipe, **settings).fit({"a": [sample]})
    noise = GestureRecognizer.from_recipe(recipe, variance_floor="noise", **settings).fit(
        {"a": [sample]})
    before, after = fixed.templates_["a"][0].covars_, noise.templates_["a"][0].covars_
    x = fixed.pipeline.transform([sample])[0]
    floor = np.maximum(x.var(axis=0) / 2.0, 1e-3)
    if recipe == "default":
        assert np.array_equal(after, np.maximum(before, floor))
        assert np.any(after > before)
    else:
        mean_diagonal = np.diagonal(before, axis1=-2, axis2=-1).mean(axis=(0, 1))
        lift = np.maximum(floor - mean_diagonal, 0.0)
        assert np.any(lift > 0)
        assert np.allclose(after, before + np.diag(lift), rtol=1e-13, atol=1e-15)


# ---------------------------------------------------------------- the line
def test_a_check_exactly_on_the_line_is_accepted():
    # rule "own" with no slack: the line is the worst training sample's own
    # score per frame, so that sample lies exactly on it and is accepted
    vocabulary = {"a": [_walk(s) for s in (1, 2, 3)], "b": [_walk(s) for s in (4, 5)]}
    recognizer = GestureRecognizer(n_copies=0, n_iter=2, trim=False, threshold_rule="own",
                                   rejection_slack=0.0).fit(vocabulary)
    samples = [array for label in recognizer.labels_ for array in recognizer.samples_[label]]
    predictions = recognizer.predict_many(samples)
    on_line = [p for p in predictions if p.check == recognizer.thresholds_[p.best_label]]
    assert on_line and all(p.accepted for p in predictions)


def test_an_unfitted_recognizer_says_what_to_do():
    from workbench.checks import NotFittedError

    for call in (lambda r: r.predict(np.ones((20, 3))), lambda r: r.models,
                 lambda r: r.score_many([np.ones((20, 3))])):
        with pytest.raises(NotFittedError) as caught:
            call(GestureRecognizer())
        assert str(caught.value) == "GestureRecognizer is not fitted: call fit() or load() first"


# ---------------------------------------------------------------- noise of the copies
def test_a_still_sample_trains_with_copies_and_no_noise():
    # a gesture that does not move has no signal to scale noise by: its copies
    # are the sample itself, so its template is the one trained without copies
    still = np.tile([0.0, 0.0, 1.0], (30, 1))
    vocabulary = {"moving": [_walk(3, 30)], "still": [still]}
    with_copies = GestureRecognizer(n_copies=3, n_iter=2, trim=False, time_warp=0.0,
                                    rotation=0.0, amplitude=0.0).fit(vocabulary)
    copies = with_copies._copies(still, 5)
    assert len(copies) == 3
    expected = with_copies.pipeline.transform([still])[0]
    assert all(np.array_equal(copy, expected) for copy in copies)


def test_axes_that_read_the_same_still_get_noise():
    # the three axes equal in every frame: each axis moves, so the copies are noisy
    t = np.linspace(0.0, 1.0, 40)
    same = np.repeat(np.sin(2 * np.pi * t)[:, None], 3, axis=1)
    recognizer = GestureRecognizer(n_copies=2, n_iter=1, trim=False, time_warp=0.0,
                                   rotation=0.0, amplitude=0.0).fit({"a": [same]})
    features = recognizer.pipeline.transform([same])[0]
    for copy in recognizer._copies(same, 5):
        assert not np.allclose(copy, features)


@pytest.mark.parametrize("snr", [0.0, -1.0, float("inf")])
def test_a_bad_snr_is_refused_whatever_the_samples(snr):
    still = np.tile([0.0, 0.0, 1.0], (30, 1))
    with pytest.raises(ValueError, match=r"snr must be a positive number, got"):
        GestureRecognizer(n_copies=2, snr=snr).fit({"still": [still]})
    # no copies, or copies without noise: the snr is not used
    GestureRecognizer(n_copies=0, n_iter=1, snr=snr).fit({"still": [still]})
    GestureRecognizer(n_copies=2, n_iter=1, snr=snr, noise="none").fit({"still": [still]})


# ---------------------------------------------------------------- calibrated lines
def test_calibrated_lines_with_fresh_copies_by_hand():
    # one template per gesture from both its samples.
    # positives: each sample of c under c's template, and fresh copies of
    # c's samples (augment seeded 10_000_019 + 1000 c + sample index) under c's
    # templates; negatives: the other gestures' samples. Scores per frame by a
    # plain Forward pass ending in the last state.
    from tests.recognition.forward_oracle import forward_log
    from workbench.recognition.augment import augment

    vocabulary = {"a": [_walk(52), _walk(51)], "b": [_walk(54), _walk(53)]}
    recognizer = GestureRecognizer(threshold_rule="calibrated", templates="class", n_copies=2,
                                   n_iter=2, trim=False, rejection=0.4,
                                   rejection_slack=0.1).fit(vocabulary)

    def per_frame(model, x):
        return forward_log(model.startprob_, model.transmat_, model.means_[:, 0],
                           model.covars_[:, 0], x, True) / x.shape[0]

    pipeline = recognizer.pipeline
    set_by_copies, by_second = [], []
    for c, label in enumerate(recognizer.labels_):
        models = recognizer.templates_[label]
        originals, fresh, negatives = [], [], []
        for owner in recognizer.labels_:
            for index, sample in enumerate(recognizer.samples_[owner]):
                values = [per_frame(m, pipeline.transform([sample])[0]) for m in models]
                if owner != label:
                    negatives.append(max(values))
                    continue
                originals.append(values[0])       # the class template (it has no other)
                copies = augment(sample, 2, 4.0, seed=10_000_019 + 1000 * c + index,
                                 time_warp_strength=0.3, rotation_deg=10.0, amplitude=0.2)
                for x in pipeline.transform(list(copies)):
                    fresh.append((max(per_frame(m, x) for m in models), index))
        worst, best_negative = min(originals + [v for v, _ in fresh]), max(negatives)
        expected = min(worst - 0.1, best_negative + 0.4 * (worst - best_negative))
        assert recognizer.thresholds_[label] == pytest.approx(expected, rel=1e-9, abs=1e-9)
        set_by_copies.append(min(fresh)[0] < min(originals))
        by_second.append(min(fresh)[1] == 1)
    assert all(set_by_copies)                  # a fresh copy is the worst positive
    assert any(by_second)                      # for one gesture a copy of its second sample


# ---------------------------------------------------------------- training messages
def test_every_refused_vocabulary_gets_its_whole_message():
    sample = _walk(61)

    def refused(vocabulary) -> str:
        with pytest.raises(ValueError) as caught:
            GestureRecognizer(n_copies=0, n_iter=1).fit(vocabulary)
        return str(caught.value)

    assert refused({}) == "the vocabulary is empty: give {label: [recordings...]}"
    assert refused([("a", sample)]) == "the vocabulary is empty: give {label: [recordings...]}"
    assert refused({1: [sample], "1": [sample]}) == \
        "two gestures have the same name once written as text"
    assert refused({"unknown": [sample]}) == \
        "'unknown' is reserved for rejected gestures; rename that gesture"
    assert refused({"a": []}) == "gesture 'a' has no samples"
    assert refused({"a": [sample, np.zeros((0, 3))]}) == \
        "gesture 'a', sample 1: it is empty (no samples in the press window)"
    assert refused({"a": [sample], "b": [sample[:, :2]]}) == \
        "samples have different numbers of axes: [2, 3]"
    # a stack of samples is (N, n, d); one of more dimensions is refused sample by sample
    stack = np.stack([sample, sample])[None]
    assert refused({"a": stack}) == \
        "a gesture must be a Recording or an (n, d) array, got shape (2, 40, 3)"


# ---------------------------------------------------------------- the feature pipeline's settings
def test_the_pipeline_gets_every_feature_setting():
    sample = _walk(62, 40)
    # frame_step 3: 40 samples become ceil(40 / 3) = 14 frames
    stepped = GestureRecognizer(n_copies=0, n_iter=1, trim=False, frame_step=3).fit({"a": [sample]})
    assert stepped.pipeline.transform([sample])[0].shape == (14, 3)
    # velocities double the 3 axes to 6 features: 8 components are clipped to 6
    clipped = GestureRecognizer(n_copies=0, n_iter=1, trim=False, derivatives=True,
                                n_components=8).fit({"a": [sample]})
    assert clipped.pipeline.n_components_ == 6
    # standardised: the frames' mean and spread over the training frames
    scaled = GestureRecognizer(n_copies=0, n_iter=1, trim=False, standardize=True).fit(
        {"a": [sample], "b": [_walk(63, 40)]})
    frames = np.concatenate([scaled.pipeline.resampled(s) for label in scaled.labels_
                             for s in scaled.samples_[label]])
    assert np.allclose(scaled.pipeline.scale_mean_, frames.mean(axis=0), rtol=1e-12)
    assert np.allclose(scaled.pipeline.scale_std_, frames.std(axis=0), rtol=1e-12)


def test_a_loaded_recognizer_scores_the_normalized_checks(tmp_path):
    # a loaded recogniser has built none of its scoring structures yet: more than
    # four gestures take the batched path, whose check scores single templates
    vocabulary = {"a": [_walk(71), _walk(72)], "b": [_walk(73)]}
    trained = GestureRecognizer(threshold_rule="normalized", n_copies=0, n_iter=2, trim=False,
                                rejection_slack=0.5).fit(vocabulary)
    loaded = GestureRecognizer.load(trained.save(tmp_path / "model.json"))
    probes = [_tilted(_walk(s), 10.0 * s - 700.0) for s in (71, 72, 73, 74, 75)]
    for array, p in zip(probes, loaded.predict_many(probes)):
        _assert_prediction(loaded, array, p)


@pytest.mark.parametrize("params, message", [
    (dict(augment_space="pixels"), "augment_space must be 'raw' or 'features', got 'pixels'"),
    (dict(augment_space="features", rotation=5.0),
     "rotation turns the remote's axes: it needs augment_space='raw'"),
    (dict(templates="all"), "templates must be one of ('class', 'sample'), got 'all'"),
    (dict(variance_floor="none"), "variance_floor must be one of ('fixed', 'noise'), got 'none'"),
    (dict(max_skip=-1),
     "max_skip must be >= 0 and needs topology='left-right', got -1 with 'left-right'"),
    (dict(topology="ergodic", max_skip=1, threshold_rule="own"),
     "max_skip must be >= 0 and needs topology='left-right', got 1 with 'ergodic'"),
    (dict(threshold_rule="best"), "threshold_rule must be one of ('threshold-model', "
                                  "'normalized', 'own', 'calibrated'), got 'best'"),
    (dict(n_mix=2), "threshold_rule='threshold-model' needs left-right templates of one "
                    "diagonal Gaussian per state, one per sample (topology='left-right', "
                    "covariance_type='diag', n_mix=1, templates='sample')"),
    (dict(max_templates=0), "max_templates must be >= 1, got 0"),
])
def test_every_refused_setting_gets_its_whole_message(params, message):
    with pytest.raises(ValueError) as caught:
        GestureRecognizer(**params).fit({"a": [_walk(64)]})
    assert str(caught.value) == message


# ---------------------------------------------------------------- padded banks
def _chain_model(n_states, backward=False, seed=0):
    """A left-right chain of one diagonal Gaussian per state (with ``backward``
    also a step back from every state: not left-right)."""
    from workbench.recognition.hmm import GaussianMixtureHMM

    rng = np.random.default_rng(seed)
    transmat = np.eye(n_states) * 0.6 + np.eye(n_states, k=1) * 0.4
    transmat[-1, -1] = 1.0
    if backward:
        transmat = np.eye(n_states) * 0.5 + np.eye(n_states, k=1) * 0.3 + np.eye(n_states, k=-1) * 0.2
        transmat /= transmat.sum(axis=1, keepdims=True)
    return GaussianMixtureHMM.from_parameters(np.eye(n_states)[0], transmat,
                                              np.ones((n_states, 1)),
                                              rng.normal(size=(n_states, 1, 2)),
                                              np.ones((n_states, 1, 2)), covariance_type="diag")


def test_only_left_right_templates_of_different_sizes_are_padded():
    from workbench.recognition.recognizer import _padded_bank

    def sizes(models, one_size=False):
        return sorted(g["S"] for g in _padded_bank(models, one_size=one_size).groups)

    # two sizes: each padded to its bucket (3 stays, 5 -> 6)
    assert sizes([_chain_model(3), _chain_model(5)]) == [3, 6]
    # one size: nothing to pad
    assert sizes([_chain_model(5), _chain_model(5, seed=1)]) == [5]
    # a step back anywhere (here only to the previous state): no padding at all
    assert sizes([_chain_model(3), _chain_model(5, backward=True)]) == [3, 5]
    assert sizes([_chain_model(3), _chain_model(5, backward=True)], one_size=True) == [3, 5]
    # above the largest bucket (3072 states) a template keeps its own size
    assert sizes([_chain_model(3), _chain_model(3073)]) == [3, 3073]
