"""GaussianMixtureHMM against the definitions worked out by enumerating every
state path of short sequences (scipy's Gaussian densities for the emissions),
plus its settings, parameter checks and initialisation, value by value."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import multivariate_normal

import workbench.recognition.hmm as hmm_module
from workbench.checks import NotFittedError
from workbench.recognition.hmm import GaussianMixtureHMM


def _parameters(S=3, M=2, d=2, covariance_type="full", seed=0):
    rng = np.random.default_rng(seed)
    params = {"startprob": rng.dirichlet(np.ones(S)),
              "transmat": rng.dirichlet(np.ones(S), size=S),
              "weights": rng.dirichlet(np.ones(M), size=S),
              "means": rng.normal(scale=1.5, size=(S, M, d))}
    if covariance_type == "full":
        a = rng.normal(scale=0.5, size=(S, M, d, d))
        params["covars"] = a @ np.swapaxes(a, -1, -2) + 0.5 * np.eye(d)
    else:
        params["covars"] = rng.uniform(0.5, 2.0, size=(S, M, d))
    return params


def _component_log_densities(params, sequence):
    """log c_im N(o_t | mu_im, U_im), shape (T, S, M), from scipy."""
    weights, means, covars = params["weights"], params["means"], params["covars"]
    S, M, d = means.shape
    out = np.empty((len(sequence), S, M))
    for i, m in itertools.product(range(S), range(M)):
        cov = covars[i, m] if covars.ndim == 4 else np.diag(covars[i, m])
        with np.errstate(divide="ignore"):
            out[:, i, m] = np.log(weights[i, m]) + multivariate_normal(means[i, m], cov).logpdf(sequence)
    return out


def _paths(params, sequence):
    """Every state path of the sequence and log P(O, Q) of each: (S^T, T), (S^T,),
    plus log P(o_1..o_t, q_1..q_t) of each path's prefixes (S^T, T) and log b (T, S)."""
    log_b = logsumexp(_component_log_densities(params, sequence), axis=2)
    T, S = log_b.shape
    paths = np.array(list(itertools.product(range(S), repeat=T)))
    with np.errstate(divide="ignore"):
        log_a = np.log(params["transmat"])
        prefix = np.empty(paths.shape)
        prefix[:, 0] = np.log(params["startprob"])[paths[:, 0]] + log_b[0, paths[:, 0]]
    for t in range(1, T):
        prefix[:, t] = prefix[:, t - 1] + log_a[paths[:, t - 1], paths[:, t]] + log_b[t, paths[:, t]]
    return paths, prefix[:, -1], prefix, log_b


def _by_enumeration(params, sequence):
    """log P(O), the Forward lattice, gamma (T, S), xi (T-1, S, S) and the best path."""
    paths, joint, prefix, _ = _paths(params, sequence)
    T, S = paths.shape[1], params["startprob"].shape[0]
    score = logsumexp(joint)
    weight = np.exp(joint - score)
    gamma = np.zeros((T, S))
    xi = np.zeros((max(T - 1, 0), S, S))
    lattice = np.empty((T, S))
    for t in range(T):
        np.add.at(gamma[t], paths[:, t], weight)
        for i in range(S):
            # each prefix ending in i at t is shared by S^(T-1-t) whole paths
            lattice[t, i] = logsumexp(prefix[paths[:, t] == i, t]) - (T - 1 - t) * np.log(S)
        if t < T - 1:
            np.add.at(xi[t], (paths[:, t], paths[:, t + 1]), weight)
    best = int(np.argmax(joint))
    return score, lattice, gamma, xi, paths[best], joint[best]


def _one_em_step(params, sequences, center="updated"):
    """The Baum-Welch update of one iteration written out from gamma, xi and the
    components' shares, and the log-likelihood it starts from."""
    S, M, d = params["means"].shape
    full = params["covars"].ndim == 4
    start, trans = np.zeros(S), np.zeros((S, S))
    occupancy = np.zeros((S, M))
    first = np.zeros((S, M, d))
    total = 0.0
    frames, resp = [], []
    for sequence in sequences:
        score, _, gamma, xi, _, _ = _by_enumeration(params, sequence)
        total += score
        start += gamma[0]
        trans += xi.sum(axis=0)
        components = _component_log_densities(params, sequence)
        shares = np.exp(components - logsumexp(components, axis=2, keepdims=True))
        r = gamma[:, :, None] * shares                                  # (T, S, M)
        occupancy += r.sum(axis=0)
        first += np.einsum("tsm,td->smd", r, sequence)
        frames.append(sequence)
        resp.append(r)
    means = first / occupancy[..., None]
    centre = params["means"] if center == "previous" else means
    second = np.zeros((S, M, d, d))
    for sequence, r in zip(frames, resp):
        diff = sequence[:, None, None, :] - centre[None]                # (T, S, M, d)
        second += np.einsum("tsm,tsmi,tsmj->smij", r, diff, diff)
    covars = second / occupancy[..., None, None]
    if not full:
        covars = np.diagonal(covars, axis1=-2, axis2=-1).copy()
    rows = trans.sum(axis=1, keepdims=True)
    # a state that no transition leaves keeps its row
    transmat = np.where(rows > 0, trans / np.where(rows > 0, rows, 1.0), params["transmat"])
    return {"startprob": start / start.sum(), "transmat": transmat,
            "weights": occupancy / occupancy.sum(axis=1, keepdims=True),
            "means": means, "covars": covars}, total


@pytest.fixture(params=["diag", "full"])
def covariance_type(request):
    return request.param


# ---------------------------------------------------------------- scoring, lattice, posteriors, Viterbi

@pytest.mark.parametrize("topology", ["ergodic", "left-right"])
def test_scores_lattice_posteriors_and_viterbi_equal_path_enumeration(covariance_type, topology):
    params = _parameters(3, 2, 2, covariance_type, seed=1)
    if topology == "left-right":  # structural zeros: log 0 = -inf in every recursion
        params["startprob"] = np.array([0.7, 0.3, 0.0])
        params["transmat"] = np.array([[0.6, 0.4, 0.0], [0.0, 0.5, 0.5], [0.0, 0.0, 1.0]])
    model = GaussianMixtureHMM.from_parameters(**params)
    rng = np.random.default_rng(2)
    sequences = rng.normal(scale=1.5, size=(3, 5, 2))
    for sequence in sequences:
        score, lattice, gamma, _, best_path, best_log_p = _by_enumeration(params, sequence)
        assert model.score(sequence) == pytest.approx(score, rel=1e-10, abs=1e-10)
        np.testing.assert_allclose(model.forward_lattice(sequence), lattice, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(model.posteriors(sequence), gamma, rtol=1e-9, atol=1e-12)
        log_p, states = model.decode(sequence)
        np.testing.assert_array_equal(states, best_path)
        assert log_p == pytest.approx(best_log_p, rel=1e-10, abs=1e-10)
        np.testing.assert_array_equal(model.predict(sequence), best_path)
        assert states.dtype.kind == "i"
    scores = [_by_enumeration(params, s)[0] for s in sequences]
    np.testing.assert_allclose(model.score_batch(sequences), scores, rtol=1e-10)        # one batch
    np.testing.assert_allclose(model.score_batch(list(sequences)), scores, rtol=1e-10)  # a list
    one = model.score_batch(sequences[1])                                               # one (T, d)
    assert one.shape == (1,) and one[0] == pytest.approx(scores[1], rel=1e-10)


def test_viterbi_takes_the_best_path_not_the_best_states():
    """Two states whose best frame-by-frame choice is a forbidden path: Viterbi
    must take the best allowed one (worked out by hand)."""
    params = {"startprob": np.array([0.5, 0.5]),
              "transmat": np.array([[1.0, 0.0], [0.0, 1.0]]),      # no switching at all
              "weights": np.ones((2, 1)), "means": np.array([[[0.0]], [[10.0]]]),
              "covars": np.ones((2, 1, 1))}
    model = GaussianMixtureHMM.from_parameters(**params)
    sequence = np.array([[0.0], [0.0], [10.0]])   # state 0, 0, then 1 frame by frame
    log_p, states = model.decode(sequence)
    # staying in 0: log 0.5 + 3 log N(.|0,1) with the last frame 10 away: -50 - 1.5 log(2 pi)
    expected = np.log(0.5) - 1.5 * np.log(2 * np.pi) - 50.0
    np.testing.assert_array_equal(states, [0, 0, 0])
    assert log_p == pytest.approx(expected, rel=1e-12)


# ---------------------------------------------------------------- one Baum-Welch iteration

@pytest.mark.parametrize("center", ["updated", "previous"])
@pytest.mark.parametrize("recursions", ["scaled", "log space"])
@pytest.mark.parametrize("n_frames", [2, 4])
def test_one_iteration_equals_the_update_written_out(covariance_type, center, recursions, n_frames,
                                                     monkeypatch):
    params = _parameters(3, 2, 2, covariance_type, seed=3)
    rng = np.random.default_rng(4)
    X = rng.normal(scale=1.5, size=(3, n_frames, 2))
    if recursions == "log space":
        monkeypatch.setattr(hmm_module, "scaled_forward", lambda *args: None)
    expected, total = _one_em_step(params, X, center)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9,
                                               covariance_center=center).fit(X)
    assert model.n_iter_ == 1 and len(model.history_) == 1
    assert model.history_[0] == pytest.approx(total, rel=1e-10)
    for name, value in expected.items():
        np.testing.assert_allclose(getattr(model, name + "_"), value, rtol=1e-8, atol=1e-11,
                                   err_msg=name)


@pytest.mark.parametrize("recursions", ["scaled", "log space"])
def test_one_frame_sequences_leave_the_transitions_alone(recursions, monkeypatch):
    params = _parameters(3, 2, 2, "diag", seed=5)
    X = np.random.default_rng(6).normal(size=(4, 1, 2))
    if recursions == "log space":
        monkeypatch.setattr(hmm_module, "scaled_forward", lambda *args: None)
    expected, _ = _one_em_step(params, X)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9).fit(X)
    np.testing.assert_array_equal(model.transmat_, params["transmat"])   # no transition was seen
    np.testing.assert_allclose(model.startprob_, expected["startprob"], rtol=1e-9)
    np.testing.assert_allclose(model.means_, expected["means"], rtol=1e-8)


def test_a_state_left_by_no_transition_keeps_its_row():
    """State 2 is reached only at the last frame: no transition leaves it, so its
    row keeps its probabilities while the others are re-estimated."""
    params = _parameters(3, 1, 1, "diag", seed=7)
    params["startprob"] = np.array([1.0, 0.0, 0.0])
    params["transmat"] = np.array([[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.2, 0.3, 0.5]])
    X = np.random.default_rng(8).normal(size=(2, 3, 1))
    # with 3 frames starting in 0, state 2 can only be the last: xi(2, .) = 0
    expected, _ = _one_em_step(params, X)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9).fit(X)
    np.testing.assert_array_equal(model.transmat_[2], params["transmat"][2])
    np.testing.assert_allclose(model.transmat_[:2], expected["transmat"][:2], rtol=1e-9, atol=1e-14)


def test_expected_transitions_when_the_shift_would_overflow():
    """The sum of xi over (N, T-1) against the definition; the best forward and
    backward states are far apart, so exp(m1 + m2 - log P) is ~e^708 and a
    product of it would overflow: the log-space sum must be taken."""
    rng = np.random.default_rng(9)
    N, T, S = 2, 6, 3
    transmat = np.array([[0.5, 1e-300, 0.5], [0.3, 0.4, 0.3], [0.2, 0.3, 0.5]])
    transmat /= transmat.sum(axis=1, keepdims=True)
    log_alpha = rng.normal(size=(N, T, S)) - 50.0
    log_b_beta = rng.normal(size=(N, T, S)) - 50.0
    log_alpha[..., 0] += 400.0        # the best forward state: 0
    log_b_beta[..., 1] += 400.0       # the best backward state: 1, and A[0, 1] is 1e-300
    log_p = np.zeros(N) + (log_alpha[:, :-1].max(axis=2) + log_b_beta[:, 1:].max(axis=2)).min() - 708.0
    expected = np.zeros((S, S))
    for n, t, i, j in itertools.product(range(N), range(T - 1), range(S), range(S)):
        expected[i, j] += np.exp(log_alpha[n, t, i] + np.log(transmat[i, j]) + log_b_beta[n, t + 1, j]
                                 - log_p[n])
    assert np.all(np.isfinite(expected))
    with np.errstate(over="ignore", invalid="ignore"):
        got = hmm_module._expected_transitions(log_alpha, log_b_beta, log_p, transmat, np.log(transmat))
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_expected_transitions_ordinary_case():
    rng = np.random.default_rng(24)
    N, T, S = 3, 5, 3
    transmat = rng.dirichlet(np.ones(S), size=S)
    log_alpha = rng.normal(size=(N, T, S))
    log_b_beta = rng.normal(size=(N, T, S))
    log_p = rng.normal(size=N)
    expected = np.zeros((S, S))
    for n, t, i, j in itertools.product(range(N), range(T - 1), range(S), range(S)):
        expected[i, j] += transmat[i, j] * np.exp(log_alpha[n, t, i] + log_b_beta[n, t + 1, j] - log_p[n])
    got = hmm_module._expected_transitions(log_alpha, log_b_beta, log_p, transmat, np.log(transmat))
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_expected_transitions_with_an_impossible_frame():
    """A frame no state can have (log alpha = -inf everywhere) adds nothing; the
    shift is not finite there, so the log-space sum is taken."""
    rng = np.random.default_rng(10)
    N, T, S = 1, 4, 2
    transmat = np.array([[0.7, 0.3], [0.4, 0.6]])
    log_alpha = rng.normal(size=(N, T, S))
    log_b_beta = rng.normal(size=(N, T, S))
    log_alpha[0, 1] = -np.inf
    log_p = np.array([1.5])
    expected = np.zeros((S, S))
    for t, i, j in itertools.product((0, 2), range(S), range(S)):
        expected[i, j] += transmat[i, j] * np.exp(log_alpha[0, t, i] + log_b_beta[0, t + 1, j] - log_p[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        got = hmm_module._expected_transitions(log_alpha, log_b_beta, log_p, transmat, np.log(transmat))
    np.testing.assert_allclose(got, expected, rtol=1e-12)


# ---------------------------------------------------------------- the training loop

def test_convergence_stops_after_the_second_iteration_with_a_huge_tolerance():
    params = _parameters(2, 2, 2, "diag", seed=11)
    X = np.random.default_rng(12).normal(size=(4, 8, 2))
    seen = []
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=10, tol=1e9).fit(
        X, on_iteration=lambda i, ll: seen.append((i, ll)))
    assert model.converged_ is True
    assert model.n_iter_ == 2 and len(model.history_) == 2
    assert [i for i, _ in seen] == [0, 1] and [ll for _, ll in seen] == model.history_
    running = GaussianMixtureHMM.from_parameters(**params, n_iter=3, tol=-np.inf).fit(X)
    assert running.converged_ is False and running.n_iter_ == 3
    # a tolerance just above the first iteration's gain stops after the second, just below it does not
    gain = running.history_[1] - running.history_[0]
    assert gain > 0
    stopped = GaussianMixtureHMM.from_parameters(**params, n_iter=3, tol=gain * 1.000001).fit(X)
    assert stopped.n_iter_ == 2 and stopped.converged_
    going = GaussianMixtureHMM.from_parameters(**params, n_iter=3, tol=gain * 0.999999).fit(X)
    assert going.n_iter_ == 3


def test_no_iteration_keeps_the_parameters_given():
    params = _parameters(3, 2, 2, "full", seed=13)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=0).fit(np.zeros((2, 6, 2)))
    assert model.history_ == [] and model.n_iter_ == 0 and model.converged_ is False
    for name, value in params.items():
        np.testing.assert_array_equal(getattr(model, name + "_"), value)


def test_initialisation_of_each_named_parameter():
    """``init_params`` names what ``fit`` sets from the data (checked with no
    iteration): the chain from the mean length, 1/M weights, the slices' means."""
    params = _parameters(3, 2, 2, "diag", seed=14)       # covariances 0.5 to 2, means around 0
    X = 0.1 * np.random.default_rng(15).normal(size=(6, 20, 2)) + 5.0
    for letters in ("s", "t", "w", "m", "c", "st", "mc"):
        model = GaussianMixtureHMM.from_parameters(**params, n_iter=0, min_covar=1e-9)
        model.init_params = letters
        model.fit(X)
        stay = 1.0 - 3 / 20           # from the 20 frames a sequence, not the 6 sequences
        chain = {"startprob": np.full(3, 1 / 3),
                 "transmat": np.where(np.eye(3) == 1, stay, (1 - stay) / 2),
                 "weights": np.full((3, 2), 0.5)}
        for name, letter in (("startprob", "s"), ("transmat", "t"), ("weights", "w"),
                             ("means", "m"), ("covars", "c")):
            value = getattr(model, name + "_")
            if letter not in letters:
                np.testing.assert_array_equal(value, params[name], err_msg=f"{letters}: {name}")
            elif name in chain:
                np.testing.assert_allclose(value, chain[name], rtol=1e-12, err_msg=f"{letters}: {name}")
            elif name == "means":      # every state's components lie among its frames (around 5)
                assert np.all(np.abs(value - 5.0) < 0.3), letters
            else:                      # the frames' spread (0.1 squared), not the given ones
                assert np.all(value < 0.05) and np.all(value > 0), letters
    # the left-right chain: starts in the first state
    left_right = GaussianMixtureHMM(3, 2, "diag", topology="left-right", n_iter=0).fit(X)
    np.testing.assert_array_equal(left_right.startprob_, [1.0, 0.0, 0.0])
    assert left_right.transmat_[0, 1] == pytest.approx(3 / 20)


def test_mean_length_is_over_the_batches_of_each_length():
    X = [np.zeros((10, 1)), np.zeros((10, 1)), np.zeros((10, 1)), np.ones((30, 1))]
    params = _parameters(2, 1, 1, "diag", seed=16)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=0)
    model.init_params = "t"
    model.fit(X)
    stay = 1.0 - 2 / 20.0        # the batches are 10 and 30 frames long: mean 20
    np.testing.assert_allclose(model.transmat_, [[stay, 1 - stay], [1 - stay, stay]], rtol=1e-12)


def test_the_covariance_floor_is_applied_before_the_first_iteration():
    params = _parameters(2, 1, 2, "diag", seed=17)
    params["covars"][0, 0, 1] = 1e-6
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=0, min_covar=0.01).fit(np.zeros((1, 4, 2)))
    assert model.covars_[0, 0, 1] == 0.01
    np.testing.assert_array_equal(model.covars_[1], params["covars"][1])


# ---------------------------------------------------------------- set-up and checks

def test_from_parameters_reads_the_shapes_and_stores_float_copies():
    params = _parameters(4, 3, 2, "diag", seed=18)
    model = GaussianMixtureHMM.from_parameters(**params)
    assert (model.n_states, model.n_mix, model.n_features) == (4, 3, 2)
    assert model.covariance_type == "diag" and model.init_params == ""
    assert GaussianMixtureHMM.from_parameters(**_parameters(2, 3, 1, "full")).covariance_type == "full"
    # integer lists become float64 arrays; the model holds copies
    ints = {"startprob": [1, 0], "transmat": [[1, 0], [0, 1]], "weights": [[1], [1]],
            "means": [[[0, 1]], [[2, 3]]], "covars": [[[1, 2]], [[3, 4]]]}
    model = GaussianMixtureHMM.from_parameters(**ints)
    for name in ints:
        assert getattr(model, name + "_").dtype == np.float64, name
    means = np.zeros((2, 1, 2))
    model = GaussianMixtureHMM.from_parameters(ints["startprob"], ints["transmat"], ints["weights"], means,
                                               np.ones((2, 1, 2)))
    means[0, 0, 0] = 7.0
    assert model.means_[0, 0, 0] == 0.0
    # keyword settings are passed on
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=7, tol=0.5, topology="left-right")
    assert (model.n_iter, model.tol, model.topology) == (7, 0.5, "left-right")


def test_get_parameters_returns_copies():
    params = _parameters(2, 2, 2, "full", seed=19)
    model = GaussianMixtureHMM.from_parameters(**params)
    got = model.get_parameters()
    assert set(got) == {"startprob", "transmat", "weights", "means", "covars"}
    for name, value in got.items():
        np.testing.assert_array_equal(value, params[name])
        value[...] = 0.0
    np.testing.assert_array_equal(model.means_, params["means"])
    assert repr(model) == ("GaussianMixtureHMM(n_states=2, n_mix=2, covariance_type='full', "
                           "topology='ergodic')")


@pytest.mark.parametrize("settings, message", [
    (dict(covariance_type="tied"), r"covariance_type must be one of \('full', 'diag'\), got 'tied'"),
    (dict(topology="ring"), r"topology must be one of \('ergodic', 'left-right'\), got 'ring'"),
    (dict(covariance_center="middle"), r"covariance_center must be 'updated' or 'previous', got 'middle'"),
    (dict(n_states=0), r"n_states and n_mix must be >= 1, got 0, 3"),
    (dict(n_mix=0), r"n_states and n_mix must be >= 1, got 3, 0"),
    (dict(min_covar=-1e-3), r"min_covar must be >= 0, got -0.001"),
    (dict(init_params="stx"), r"init_params may contain only 's', 't', 'm', 'c', 'w'; got \['x'\]"),
    (dict(init_params="sX"), r"init_params may contain only 's', 't', 'm', 'c', 'w'; got \['X'\]"),
])
def test_settings_are_checked_before_training(settings, message):
    with pytest.raises(ValueError, match=message):
        GaussianMixtureHMM(**settings).fit(np.random.default_rng(0).normal(size=(2, 6, 2)))


def test_edge_settings_are_accepted():
    X = np.random.default_rng(20).normal(size=(3, 6, 2))
    model = GaussianMixtureHMM(1, 1, "diag", n_iter=2, min_covar=0.0).fit(X)
    assert model.transmat_.shape == (1, 1) and model.transmat_[0, 0] == 1.0


def test_parameters_are_checked():
    good = _parameters(3, 2, 2, "diag", seed=21)
    with pytest.raises(NotFittedError, match="model is not fitted: missing startprob_, transmat_, weights_"):
        GaussianMixtureHMM().score(np.zeros((3, 2)))
    shapes = [
        ("startprob", np.ones(2) / 2, r"startprob_ must have shape \(3,\), got \(2,\)"),
        ("transmat", np.ones((3, 2)) / 2, r"transmat_ must have shape \(3, 3\), got \(3, 2\)"),
        ("weights", np.ones((3, 3)) / 3, r"weights_ must have shape \(3, 2\), got \(3, 3\)"),
        ("means", np.zeros((3, 1, 2)), r"means_ must have shape \(3, 2, 2\), got \(3, 1, 2\)"),
        ("covars", np.ones((3, 2, 2, 2)), r"covars_ must have shape \(3, 2, 2\), got \(3, 2, 2, 2\)"),
    ]
    for name, value, message in shapes:      # set by hand on a model of 3 states, 2 components
        model = GaussianMixtureHMM(3, 2, "diag")
        for key, given in dict(good, **{name: value}).items():
            setattr(model, key + "_", given)
        with pytest.raises(ValueError, match=message):
            model.score(np.zeros((4, 2)))
    cases = [
        ("means", np.full((3, 2, 2), np.inf), "means_ contains NaN or infinite values"),
        ("covars", np.full((3, 2, 2), np.nan), "covars_ contains NaN or infinite values"),
        ("startprob", np.array([1.5, -0.5, 0.0]), "startprob_ must be non-negative and sum to 1 along axis 0"),
        ("startprob", np.array([0.5, 0.2, 0.2]), "startprob_ must be non-negative and sum to 1 along axis 0"),
        # rows sum to 1, columns do not: the axis matters
        ("transmat", np.array([[1.0, 0.0, 0.0]] * 3), None),
        ("transmat", np.array([[1.0, 0.0, 0.0]] * 3).T, "transmat_ must be non-negative and sum to 1 along axis 1"),
        # columns sum to 1, rows do not
        ("weights", np.array([[0.5, 0.2], [0.3, 0.3], [0.2, 0.5]]),
         "weights_ must be non-negative and sum to 1 along axis 1"),
        ("weights", np.array([[0.7, 0.3]] * 3), None),
        ("weights", np.array([[1.2, -0.2]] * 3), "weights_ must be non-negative"),
    ]
    for name, value, message in cases:
        params = dict(good, **{name: value})
        if message is None:
            GaussianMixtureHMM.from_parameters(**params)      # accepted
            continue
        with pytest.raises(ValueError, match=message):
            GaussianMixtureHMM.from_parameters(**params)
    full = _parameters(3, 2, 2, "full", seed=22)
    with pytest.raises(ValueError, match=r"covars_ must have shape \(3, 2, 2, 2\), got \(3, 2, 2\)"):
        GaussianMixtureHMM.from_parameters(**dict(full, covars=np.ones((3, 2, 2))), covariance_type="full")


def test_features_must_match_the_parameters():
    model = GaussianMixtureHMM.from_parameters(**_parameters(2, 1, 2, "diag", seed=23))
    with pytest.raises(ValueError, match="sequences have 3 features, the initial parameters 2"):
        model.fit(np.zeros((2, 5, 3)))
    with pytest.raises(ValueError, match="sequences have 3 features, the model has 2"):
        model.score(np.zeros((5, 3)))


def test_defaults_are_the_papers_model_and_settings_are_kept():
    model = GaussianMixtureHMM()
    assert (model.n_states, model.n_mix, model.covariance_type) == (3, 3, "full")   # the paper's 3 x 3, full
    assert (model.n_iter, model.tol, model.topology, model.min_covar) == (20, 1e-2, "ergodic", 1e-3)
    assert (model.covariance_center, model.init_params, model.random_state) == ("updated", "stmcw", 0)
    given = GaussianMixtureHMM(2, 4, "diag", n_iter=5, tol=0.5, topology="left-right", min_covar=0.1,
                               covariance_center="previous", init_params="mc", random_state=7)
    assert (given.n_states, given.n_mix, given.covariance_type, given.n_iter, given.tol, given.topology,
            given.min_covar, given.covariance_center, given.init_params, given.random_state) == \
        (2, 4, "diag", 5, 0.5, "left-right", 0.1, "previous", "mc", 7)


@pytest.mark.parametrize("recursions", ["scaled", "log space"])
def test_one_iteration_of_a_left_right_model_equals_the_update_written_out(recursions, monkeypatch):
    """Structural zeros (log 0 = -inf) through either recursion: no warning, and the
    update of the enumeration."""
    params = _parameters(3, 2, 2, "full", seed=25)
    params["startprob"] = np.array([0.8, 0.2, 0.0])
    params["transmat"] = np.array([[0.6, 0.4, 0.0], [0.0, 0.7, 0.3], [0.0, 0.0, 1.0]])
    X = np.random.default_rng(26).normal(scale=1.5, size=(3, 5, 2))
    if recursions == "log space":
        monkeypatch.setattr(hmm_module, "scaled_forward", lambda *args: None)
    expected, total = _one_em_step(params, X)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9,
                                               topology="left-right").fit(X)
    assert model.history_[0] == pytest.approx(total, rel=1e-10)
    for name, value in expected.items():
        np.testing.assert_allclose(getattr(model, name + "_"), value, rtol=1e-8, atol=1e-11, err_msg=name)


@pytest.mark.parametrize("recursions", ["scaled", "log space"])
def test_a_transition_of_probability_1e_300_is_reestimated(recursions, monkeypatch):
    """State 0 emits around 0, state 1 around 100, and 0 -> 1 has probability 1e-300:
    the one switch of 0, 0, 0, 100, 100 goes through it, so the best forward and backward
    states are e^690 apart and the transitions are summed in log space. By hand: of the 3
    transitions out of state 0, one is the switch."""
    params = {"startprob": np.array([1.0, 0.0]),
              "transmat": np.array([[1.0 - 1e-300, 1e-300], [0.0, 1.0]]),
              "weights": np.ones((2, 1)), "means": np.array([[[0.0]], [[100.0]]]),
              "covars": np.ones((2, 1, 1))}
    X = np.array([[[0.0], [0.0], [0.0], [100.0], [100.0]]])
    if recursions == "log space":
        monkeypatch.setattr(hmm_module, "scaled_forward", lambda *args: None)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9).fit(X)
    np.testing.assert_allclose(model.transmat_, [[2 / 3, 1 / 3], [0.0, 1.0]], rtol=1e-12)
    # log P: the one path, log(1e-300) and five N(x | x, 1)
    assert model.history_[0] == pytest.approx(np.log(1e-300) - 2.5 * np.log(2 * np.pi), rel=1e-12)


def test_one_iteration_over_sequences_of_several_lengths():
    """Sequences of 3 and 4 frames are two batches; the statistics of both add up."""
    params = _parameters(3, 2, 2, "diag", seed=27)
    rng = np.random.default_rng(28)
    X = [rng.normal(scale=1.5, size=(n, 2)) for n in (4, 3, 4, 3, 3)]
    expected, total = _one_em_step(params, X)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9).fit(X)
    assert model.history_[0] == pytest.approx(total, rel=1e-10)
    for name, value in expected.items():
        np.testing.assert_allclose(getattr(model, name + "_"), value, rtol=1e-8, atol=1e-11, err_msg=name)


def test_a_tiny_positive_tolerance_runs_every_iteration():
    params = _parameters(2, 2, 2, "diag", seed=29)
    X = np.random.default_rng(30).normal(size=(4, 8, 2))
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=5, tol=1e-300).fit(X)
    assert np.all(np.diff(model.history_) > 1e-300)      # every gain is above it
    assert model.n_iter_ == 5 and not model.converged_


def test_the_seed_makes_training_repeatable():
    """Identical frames: the components are separated only by the seeded jitter."""
    X = np.ones((3, 6, 2))
    first = GaussianMixtureHMM(2, 3, "diag", n_iter=0).fit(X)
    again = GaussianMixtureHMM(2, 3, "diag", n_iter=0).fit(X)
    other = GaussianMixtureHMM(2, 3, "diag", n_iter=0, random_state=1).fit(X)
    np.testing.assert_array_equal(first.means_, again.means_)
    assert not np.array_equal(first.means_, other.means_)
    assert np.abs(first.means_ - 1.0).max() < 1e-4


def test_a_row_holding_a_one_and_a_tiny_probability_is_reestimated():
    """[1, 1e-20] sums to 1 in floating point: the 1 is an ordinary probability, its
    expected transitions count like any other (the update of the enumeration)."""
    params = _parameters(2, 1, 1, "diag", seed=31)
    params["transmat"] = np.array([[1.0, 1e-20], [0.3, 0.7]])
    X = np.random.default_rng(32).normal(size=(3, 4, 1))
    expected, _ = _one_em_step(params, X)
    model = GaussianMixtureHMM.from_parameters(**params, n_iter=1, tol=-np.inf, min_covar=1e-9).fit(X)
    np.testing.assert_allclose(model.transmat_, expected["transmat"], rtol=1e-9, atol=1e-30)
    assert model.transmat_[0, 0] > 0.99


def test_an_iteration_that_gains_exactly_tol_does_not_end_training():
    """Training stops once an iteration gains less than ``tol``; a gain of exactly
    ``tol`` goes on (hmmlearn's rule too: ``delta < tol``)."""
    X = np.random.default_rng(5).normal(size=(6, 12, 2))
    free = GaussianMixtureHMM(2, 1, "diag", n_iter=6, tol=-np.inf).fit(X)
    gains = np.diff(free.history_)
    assert len(free.history_) == 6 and gains[0] > gains[1] > gains[2] > 0, gains
    tol = free.history_[2] - free.history_[1]  # the second gain, computed as fit does
    stopped = GaussianMixtureHMM(2, 1, "diag", n_iter=6, tol=tol).fit(X)
    # the second gain equals tol: on; the third is smaller: stop after four iterations
    assert stopped.history_ == free.history_[:4] and stopped.converged_


def test_a_state_left_exactly_at_the_occupancy_floor_keeps_its_transitions():
    """A state whose expected transitions sum to the floor (1e-10) or less keeps its
    row; only a larger sum is normalised into new probabilities."""
    X = np.random.default_rng(6).normal(size=(4, 10, 2))
    model = GaussianMixtureHMM(2, 1, "diag", n_iter=2).fit(X)
    start, trans, mixtures, _ = model._estep(hmm_module.as_batches(X))
    assert hmm_module._MIN_OCCUPANCY == 1e-10
    trans = np.array(trans, dtype=float)
    trans[0] = [1e-10, 0.0]  # the floor exactly
    before = model.transmat_.copy()
    model._mstep(start, trans, mixtures)
    np.testing.assert_array_equal(model.transmat_[0], before[0])
    np.testing.assert_allclose(model.transmat_[1], trans[1] / trans[1].sum())


@pytest.mark.parametrize("n_mix, topology", [(1, "left-right"), (2, "ergodic"), (2, "left-right")])
def test_training_does_not_depend_on_the_callers_floating_point_settings(n_mix, topology):
    """Two clusters 10 standard deviations apart: the posteriors and the mixture
    statistics of the far state underflow. Under np.errstate(all="raise") (a caller
    hunting a bug with np.seterr) training and scoring give exactly what they give
    under numpy's defaults."""
    rng = np.random.default_rng(0)
    x = (np.concatenate([rng.normal(0, 1, (20, 2)), rng.normal(10, 1, (20, 2))])[None].repeat(3, 0)
         + rng.normal(0, 0.1, (3, 40, 2)))
    settings = dict(n_states=3, n_mix=n_mix, n_iter=5, random_state=0, topology=topology)
    relaxed = GaussianMixtureHMM(**settings).fit(x)
    with np.errstate(all="raise"):
        strict = GaussianMixtureHMM(**settings).fit(x)
        scores = strict.score_batch(x)
        path = strict.decode(x[0])[1]
    assert strict.history_ == relaxed.history_
    for name, value in relaxed.get_parameters().items():
        np.testing.assert_array_equal(strict.get_parameters()[name], value)
    np.testing.assert_array_equal(scores, relaxed.score_batch(x))
    np.testing.assert_array_equal(path, relaxed.decode(x[0])[1])
