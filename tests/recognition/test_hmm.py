"""GaussianMixtureHMM against hmmlearn's GMMHMM (the test-only oracle), EM
monotonicity, and degenerate input."""

from __future__ import annotations

import logging
import warnings

import numpy as np
import pytest
from hmmlearn import hmm as hmmlearn_hmm  # the oracle (a test dependency)

from workbench.recognition.hmm import GaussianMixtureHMM


def _sequences(n=6, T=20, d=2, seed=0):
    """Noisy ramps: (n, T, d), with structure in time for the states to find."""
    rng = np.random.default_rng(seed)
    ramp = np.linspace(0.0, 3.0, T)[None, :, None] * np.arange(1, d + 1)
    return rng.normal(size=(n, T, d)) + ramp


def _reference(params, covariance_type, n_iter):
    """hmmlearn's GMMHMM holding exactly ``params`` (no initialisation, ML priors)."""
    model = hmmlearn_hmm.GMMHMM(
        n_components=params["means"].shape[0], n_mix=params["means"].shape[1],
        covariance_type=covariance_type, n_iter=n_iter, tol=-np.inf, init_params="",
        params="stmcw", min_covar=1e-8, implementation="log")
    for name, value in params.items():
        setattr(model, name + "_", value.copy())
    return model


def _quiet(call):
    """Run an hmmlearn call; any Python warning it emits fails the test here
    (and hmmlearn's logging warnings are kept out of the output)."""
    logger = logging.getLogger("hmmlearn")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            return call()
    finally:
        logger.setLevel(level)


@pytest.fixture(params=["diag", "full"])
def covariance_type(request):
    return request.param


def _initial(X, covariance_type, n_states=3, n_mix=2):
    start = GaussianMixtureHMM(n_states, n_mix, covariance_type, n_iter=1, random_state=0).fit(X)
    return start.get_parameters()


def test_forward_loglik_matches_hmmlearn(covariance_type):
    X = _sequences()
    params = _initial(X, covariance_type)
    ours = GaussianMixtureHMM.from_parameters(**params)
    ref = _reference(params, covariance_type, n_iter=1)
    for seq in X:
        expected = _quiet(lambda: ref.score(seq))
        assert ours.score(seq) == pytest.approx(expected, rel=1e-8, abs=0)
    total = _quiet(lambda: ref.score(X.reshape(-1, X.shape[2]), [X.shape[1]] * X.shape[0]))
    assert ours.score_batch(X).sum() == pytest.approx(total, rel=1e-8, abs=0)
    # The public lattice ends in the same number.
    lattice = ours.forward_lattice(X[0])
    assert lattice.shape == (X.shape[1], 3)
    assert np.logaddexp.reduce(lattice[-1]) == pytest.approx(ours.score(X[0]), rel=1e-12)


def test_baum_welch_history_matches_hmmlearn(covariance_type):
    X = _sequences(n=5, T=16, d=2, seed=1)
    params = _initial(X, covariance_type)
    n_iter = 6
    # hmmlearn centres the covariance update on the E-step means ("previous")
    # and never floors inside the M-step: a tiny floor keeps ours identical.
    ours = GaussianMixtureHMM.from_parameters(
        **params, n_iter=n_iter, tol=-np.inf, covariance_centre="previous", min_covar=1e-8).fit(X)
    ref = _reference(params, covariance_type, n_iter)
    _quiet(lambda: ref.fit(X.reshape(-1, X.shape[2]), [X.shape[1]] * X.shape[0]))
    ours_history = np.array(ours.history_)
    ref_history = np.array(ref.monitor_.history)
    assert ours_history.shape == ref_history.shape == (n_iter,)
    np.testing.assert_allclose(ours_history, ref_history, rtol=1e-8, atol=0)
    np.testing.assert_allclose(ours.means_, ref.means_, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ours.transmat_, ref.transmat_, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(ours.covars_, ref.covars_, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("centre", ["updated", "previous"])
@pytest.mark.parametrize("topology", ["ergodic", "left-right"])
def test_em_never_decreases(covariance_type, centre, topology):
    X = _sequences(n=8, T=24, d=3, seed=2)
    model = GaussianMixtureHMM(3, 3, covariance_type, n_iter=15, tol=-np.inf,
                               covariance_centre=centre, topology=topology).fit(X)
    history = np.array(model.history_)
    assert history.shape == (15,)
    assert np.all(np.diff(history) >= -1e-8 * np.abs(history[1:]))
    assert history[-1] > history[0]


def test_on_iteration_reports_the_history():
    X = _sequences()
    seen = []
    model = GaussianMixtureHMM(n_iter=5, tol=-np.inf).fit(X, on_iteration=lambda i, ll: seen.append((i, ll)))
    assert [i for i, _ in seen] == list(range(5))
    assert [ll for _, ll in seen] == model.history_


def test_left_right_keeps_structural_zeros():
    model = GaussianMixtureHMM(4, 2, "diag", topology="left-right", n_iter=10).fit(_sequences(T=30))
    assert np.all(np.tril(model.transmat_, -1) == 0)
    assert np.all(np.triu(model.transmat_, 2) == 0)
    assert model.startprob_[0] == pytest.approx(1.0)


def test_list_of_unequal_sequences_equals_separate_scores():
    X = _sequences()
    sequences = [X[0], X[1, :15], X[2, :10]]
    model = GaussianMixtureHMM(3, 2, "full", n_iter=5).fit(sequences)
    scores = model.score_batch(sequences)
    assert scores.shape == (3,)
    assert scores[1] == pytest.approx(model.score(X[1, :15]))


def _assert_finite(model, X):
    for name, value in model.get_parameters().items():
        assert np.all(np.isfinite(value)), name
    assert np.all(np.isfinite(model.history_))
    assert np.all(np.isfinite(model.score_batch(X)))


@pytest.mark.parametrize("case", ["constant_axis", "identical_copies", "all_constant",
                                  "more_states_than_frames", "single_frame"])
def test_degenerate_input_gives_no_nan(covariance_type, case):
    rng = np.random.default_rng(3)
    if case == "constant_axis":
        X = _sequences(d=3)
        X[..., 1] = 0.25
    elif case == "identical_copies":
        X = np.repeat(_sequences(n=1, d=2), 10, axis=0)
    elif case == "all_constant":
        X = np.ones((5, 12, 2))
    elif case == "more_states_than_frames":
        X = rng.normal(size=(4, 2, 2))
    else:
        X = rng.normal(size=(6, 1, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from numpy either
        with np.errstate(all="raise", under="ignore"):
            model = GaussianMixtureHMM(3, 3, covariance_type, n_iter=10, min_covar=1e-3).fit(X)
            _assert_finite(model, X)
    # Every covariance respects the floor.
    if covariance_type == "full":
        assert np.linalg.eigvalsh(model.covars_).min() >= 1e-3 * (1 - 1e-9)
    else:
        assert model.covars_.min() >= 1e-3


def test_unvisited_state_keeps_its_parameters():
    """A state that the start and transition probabilities make unreachable
    gets no frames: it must keep its parameters instead of dividing by zero."""
    X = _sequences(n=4, T=10, d=2)
    params = _initial(X, "diag", n_states=3, n_mix=2)
    params["startprob"] = np.array([1.0, 0.0, 0.0])
    params["transmat"] = np.array([[0.9, 0.1, 0.0], [0.1, 0.9, 0.0], [0.0, 0.0, 1.0]])
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=5, tol=-np.inf).fit(X)
    np.testing.assert_array_equal(model.means_[2], params["means"][2])
    np.testing.assert_array_equal(model.covars_[2], params["covars"][2])
    _assert_finite(model, X)


def test_viterbi_path_is_consistent():
    X = _sequences(T=30)
    model = GaussianMixtureHMM(3, 2, "diag", topology="left-right", n_iter=10).fit(X)
    log_p, states = model.decode(X[0])
    assert states.shape == (30,)
    assert np.all(np.diff(states) >= 0)  # left-right: never goes back
    assert log_p <= model.score(X[0]) + 1e-9  # one path <= the sum over all paths
    gamma = model.posteriors(X[0])
    np.testing.assert_allclose(gamma.sum(axis=1), 1.0)


def test_bad_input_gives_clear_errors():
    with pytest.raises(ValueError, match="NaN"):
        GaussianMixtureHMM().fit(np.full((2, 5, 1), np.nan))
    with pytest.raises(ValueError, match="covariance_type"):
        GaussianMixtureHMM(covariance_type="tied").fit(_sequences())
    with pytest.raises(ValueError, match="not fitted"):
        GaussianMixtureHMM().score(np.zeros((4, 2)))
    model = GaussianMixtureHMM(n_iter=2).fit(_sequences(d=2))
    with pytest.raises(ValueError, match="features"):
        model.score(np.zeros((4, 3)))


def test_top_level_export():
    import workbench

    assert workbench.GaussianMixtureHMM is GaussianMixtureHMM


def test_score_models_equals_each_models_forward():
    from workbench.recognition.hmm import score_models

    X = _sequences(n=5, T=12, d=2)
    models = [GaussianMixtureHMM(3, 2, "diag", n_iter=3).fit(X + shift) for shift in (0.0, 1.0)]
    models += [GaussianMixtureHMM(2, 3, "full", n_iter=3, topology="left-right").fit(X)]
    scores = score_models(models, X, max_cells=50)  # tiny chunks exercise the chunking
    assert scores.shape == (3, 5)
    for row, model in zip(scores, models):
        np.testing.assert_allclose(row, model.score_batch(X), rtol=1e-12)


def test_score_models_falls_back_to_log_space_on_far_outliers():
    from workbench.recognition.hmm import score_models

    X = _sequences(n=4, T=12, d=2)
    model = GaussianMixtureHMM(3, 1, "diag", topology="left-right", n_iter=5,
                               min_covar=1e-3).fit(X)
    # Far outside every state: the scaled recursion would underflow.
    outlier = X[:1].copy()
    outlier[0, 6:] += 1e4
    expected = model.score_batch(outlier)
    assert np.isfinite(expected[0])
    np.testing.assert_allclose(score_models([model], outlier)[0], expected, rtol=1e-10)


def test_scaled_and_log_space_recursions_agree(covariance_type, monkeypatch):
    """Training through the scaled recursions equals training in log space
    (the fallback), iteration by iteration."""
    import workbench.recognition.hmm as hmm_module

    X = _sequences(n=5, T=16, d=2, seed=4)
    params = _initial(X, covariance_type)
    scaled = GaussianMixtureHMM.from_parameters(**params, n_iter=4, tol=-np.inf).fit(X)
    monkeypatch.setattr(hmm_module, "scaled_forward", lambda *args: None)
    logged = GaussianMixtureHMM.from_parameters(**params, n_iter=4, tol=-np.inf).fit(X)
    np.testing.assert_allclose(scaled.history_, logged.history_, rtol=1e-12)
    for name, value in scaled.get_parameters().items():
        np.testing.assert_allclose(value, logged.get_parameters()[name], rtol=1e-9, atol=1e-12)


def test_forward_flavours_give_one_lattice():
    from workbench.recognition import forward

    rng = np.random.default_rng(5)
    S, N, T = 4, 3, 9
    transmat = rng.dirichlet(np.ones(S), size=S)
    startprob = rng.dirichlet(np.ones(S))
    log_b = rng.normal(scale=3.0, size=(N, T, S))
    log_alpha = forward.log_forward(startprob, transmat, log_b)
    alpha, scales, B, log_p = forward.scaled_forward(startprob, transmat, log_b)
    np.testing.assert_allclose(log_p, forward.logsumexp(log_alpha[:, -1], axis=1), rtol=1e-12)
    beta, _ = forward.scaled_backward(transmat, B, scales)
    log_gamma = log_alpha + forward.log_backward(transmat, log_b)
    gamma = np.exp(log_gamma - forward.logsumexp(log_gamma, axis=2)[..., None])
    np.testing.assert_allclose((alpha * beta).transpose(1, 0, 2), gamma, rtol=1e-10, atol=1e-14)
