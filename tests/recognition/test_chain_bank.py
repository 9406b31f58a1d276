"""The templates laid end to end score as the dense models do, and the
threshold model is the ergodic HMM over all their states."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.capture import simulated
from workbench.recognition.chain_bank import ChainBank, chainable, threshold_transitions
from workbench.recognition.hmm import GaussianMixtureHMM, ModelBank
from workbench.recognition.recognizer import GestureRecognizer


@pytest.fixture(scope="module")
def recognizer():
    return GestureRecognizer().fit({name: [simulated.simulate_gesture(name, seed=1)]
                                    for name in simulated.GESTURES})


@pytest.fixture(scope="module")
def models(recognizer):
    return [model for label in recognizer.labels_ for model in recognizer.templates_[label]]


@pytest.fixture(scope="module")
def probe(recognizer):
    return recognizer.features([simulated.simulate_gesture("push", seed=5)])[0]


def _dense(models, x, end):
    return np.array([ModelBank([m]).score(x[None], end_in_last_state=end)[0, 0] for m in models])


@pytest.mark.parametrize("end", [True, False])
def test_chain_scores_equal_the_dense_models(models, probe, end):
    bank = ChainBank(models)
    assert bank.n_models == len(models) and len({m.n_states for m in models}) > 1
    assert np.allclose(bank.score(probe, end_in_last_state=end), _dense(models, probe, end),
                       rtol=1e-10)
    # several sequences at once, a range of templates, and the banded steps
    many = np.stack([probe, probe[::-1].copy()])
    part = bank.score(many, end_in_last_state=end, templates=(2, 5))
    assert part.shape == (3, 2)
    assert np.allclose(part[:, 1], _dense(models[2:5], many[1], end), rtol=1e-10)
    bank._dense = None
    assert np.allclose(bank.score(probe, end_in_last_state=end), _dense(models, probe, end),
                       rtol=1e-10)


def test_threshold_model_is_the_ergodic_hmm_over_every_state(models, probe):
    bank = ChainBank(models)
    transmat = threshold_transitions(models)
    S = transmat.shape[0]
    assert S == sum(m.n_states for m in models)
    assert np.allclose(transmat.sum(axis=1), 1.0) and np.all(transmat > 0)
    ergodic = GaussianMixtureHMM.from_parameters(
        np.full(S, 1.0 / S), transmat, np.ones((S, 1)),
        np.concatenate([m.means_ for m in models]), np.concatenate([m.covars_ for m in models]),
        covariance_type="diag")
    for template in (0, 4):
        own, threshold = bank.score_with_threshold(probe, template, end_in_last_state=True)
        assert own == pytest.approx(_dense(models[template:template + 1], probe, True)[0],
                                    rel=1e-10)
        assert threshold == pytest.approx(ModelBank([ergodic]).score(probe[None])[0, 0],
                                          rel=1e-10)


def test_an_underflow_falls_back_to_log_space(models, probe, monkeypatch):
    from workbench.recognition import chain_bank

    bank = ChainBank(models)
    scaled = bank.score_with_threshold(probe, 1, end_in_last_state=True)
    # every scale counts as underflowed: the plain scores answer None (the
    # caller has the dense path), the pair comes from the log-space recursion
    monkeypatch.setattr(chain_bank, "_MIN_SCALE", 2.0)
    assert bank.score(probe) is None
    in_log_space = bank.score_with_threshold(probe, 1, end_in_last_state=True)
    assert in_log_space == pytest.approx(scaled, rel=1e-10)


def test_only_left_right_one_gaussian_models_chain(models):
    assert chainable(models)
    ergodic = GaussianMixtureHMM(3, 1, "diag", n_iter=0).fit(np.random.default_rng(0)
                                                             .normal(size=(4, 20, 3)))
    assert not chainable([ergodic]) and not chainable([])
    with pytest.raises(ValueError, match="left-right"):
        ChainBank([ergodic])


def test_many_states_score_the_threshold_model_without_its_matrix(models, probe, monkeypatch):
    from workbench.recognition import chain_bank

    dense = ChainBank(models).score_with_threshold(probe, 2, end_in_last_state=True)
    monkeypatch.setattr(chain_bank, "_DENSE_STATES", 10)
    bank = ChainBank(models)
    assert bank._dense is None
    assert bank.score_with_threshold(probe, 2, end_in_last_state=True) == pytest.approx(dense,
                                                                                       rel=1e-10)
