"""Gaussian-mixture emissions of an HMM: densities, covariance floor, M-step.

State i emits frame o with density b_i(o) = sum_m c_im N(o | mu_im, U_im)
(the paper's equation 2). Everything here is about that mixture; the Markov
chain (start, transitions, Forward and Backward) lives in
:mod:`workbench.recognition.forward` and :mod:`workbench.recognition.hmm`.

Shapes: S states, M components per state, d features, F frames; an optional
leading K axis stacks K models of the same shape (a :class:`ModelBank`).
weights (..., S, M), means (..., S, M, d), covars (..., S, M, d, d) for
"full" or (..., S, M, d) for "diag".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["COVARIANCE_TYPES", "EmissionTerms", "emission_terms", "component_log_densities",
           "mixture_log_likelihood", "floor_covariances", "MixtureStatistics", "update_mixtures"]

COVARIANCE_TYPES = ("full", "diag")
LOG_2PI = np.log(2.0 * np.pi)
# Below this many (soft) frames a state or mixture component counts as
# unvisited and keeps its previous parameters instead of dividing by ~0.
MIN_OCCUPANCY = 1e-10


@dataclass(frozen=True)
class EmissionTerms:
    """What every density evaluation needs, computed once per parameter set.

    whitening : (..., S, M, d, d) = L^-1 with U = L L^T ("full"), or the
        inverse standard deviations (..., S, M, d) ("diag").
    whitened_means : (..., S, M, d), whitening applied to the means.
    constants : (..., S, M), log c_im - (d log 2 pi + log det U_im) / 2.
    """

    full: bool
    whitening: np.ndarray
    whitened_means: np.ndarray
    constants: np.ndarray


def emission_terms(weights, means, covars, covariance_type: str) -> EmissionTerms:
    """The per-component constants of a mixture (or of a stack of them)."""
    d = means.shape[-1]
    with np.errstate(divide="ignore"):
        log_weights = np.log(weights)
    if covariance_type == "full":
        cholesky = np.linalg.cholesky(covars)
        eye = np.broadcast_to(np.eye(d), cholesky.shape)
        whitening = np.linalg.solve(cholesky, eye)
        log_det = 2.0 * np.log(np.diagonal(cholesky, axis1=-2, axis2=-1)).sum(axis=-1)
        whitened_means = np.einsum("...ij,...j->...i", whitening, means)
    else:
        whitening = 1.0 / np.sqrt(covars)
        log_det = np.log(covars).sum(axis=-1)
        whitened_means = whitening * means
    constants = log_weights - 0.5 * (d * LOG_2PI + log_det)
    return EmissionTerms(covariance_type == "full", whitening, whitened_means, constants)


def component_log_densities(frames: np.ndarray, terms: EmissionTerms) -> np.ndarray:
    """log(c_im N(o_f | mu_im, U_im)) of frames (F, d).

    Returns shape (F, S, M) for one model, (K, F, S, M) for terms stacked
    over K models.
    """
    lead = terms.constants.shape[:-2]                       # () or (K,)
    S, M = terms.constants.shape[-2:]
    F, d = frames.shape
    if terms.full:
        # z = L^-1 o - L^-1 mu for every model, state and component in one
        # matrix product: (F, d) @ (d, K*S*M*d).
        flat = terms.whitening.reshape(-1, d)
        projected = (frames @ flat.T).reshape((F,) + lead + (S, M, d))
        projected -= terms.whitened_means
        mahalanobis = np.einsum("...i,...i->...", projected, projected)   # (F, [K,] S, M)
    else:
        # sum_i p_i (x_i - mu_i)^2 = x^2 . p - 2 x . (p mu) + mu^2 . p with
        # p = 1 / variance: two matrix products instead of an (F, K, S, M, d) array.
        precision = (terms.whitening ** 2).reshape(-1, d)                   # (K*S*M, d)
        weighted_means = (terms.whitening * terms.whitened_means).reshape(-1, d)
        mean_terms = (terms.whitened_means ** 2).sum(axis=-1).reshape(-1)
        flat = (frames * frames) @ precision.T - 2.0 * (frames @ weighted_means.T) + mean_terms
        mahalanobis = np.maximum(flat, 0.0).reshape((F,) + lead + (S, M))
    densities = terms.constants - 0.5 * mahalanobis
    return np.moveaxis(densities, 0, len(lead)) if lead else densities


def mixture_log_likelihood(components: np.ndarray, *, responsibilities: bool = False):
    """log b_i(o) = log sum_m exp(components) over the last axis (M), with
    the usual shift by the largest component.

    With ``responsibilities`` also returns P(component m | state i, o), the
    same shape as ``components``, from the same exponentials.
    """
    if components.shape[-1] == 1:
        log_b = components[..., 0].copy()
        return (log_b, np.ones_like(components)) if responsibilities else log_b
    shift = components.max(axis=-1, keepdims=True)
    shift = np.where(np.isfinite(shift), shift, 0.0)
    with np.errstate(divide="ignore", under="ignore"):
        shifted = np.exp(components - shift)
        total = shifted.sum(axis=-1, keepdims=True)
        log_b = np.log(total[..., 0]) + shift[..., 0]
    if not responsibilities:
        return log_b
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = np.where(total > 0, shifted / np.where(total > 0, total, 1.0), 1.0 / shifted.shape[-1])
    return log_b, shares


def floor_covariances(covars: np.ndarray, min_covar: float, covariance_type: str) -> np.ndarray:
    """Covariances with variances (diag) or eigenvalues (full) at least
    ``min_covar``; matrices that already satisfy it are returned unchanged."""
    if covariance_type == "diag":
        return np.maximum(covars, min_covar)
    covars = 0.5 * (covars + np.swapaxes(covars, -1, -2))
    eigenvalues, eigenvectors = np.linalg.eigh(covars)
    needs = (eigenvalues < min_covar).any(axis=-1)
    if min_covar == 0.0 or not needs.any():
        return covars
    clamped = np.maximum(eigenvalues, min_covar)
    rebuilt = np.einsum("...ij,...j,...kj->...ik", eigenvectors, clamped, eigenvectors)
    return np.where(needs[..., None, None], rebuilt, covars)


class MixtureStatistics:
    """Sufficient statistics of the mixture M-step, summed over E-step batches.

    Moments are taken about a reference point (the first batch's mean frame),
    so that the covariances computed from them lose no precision to a large
    common offset of the frames. ``add`` takes frames (F, d), the component
    responsibilities inside each state (F, S, M) and the state posteriors
    gamma (F, S).
    """

    def __init__(self, n_states: int, n_mix: int, n_features: int, covariance_type: str):
        self.full = covariance_type == "full"
        S, M, d = n_states, n_mix, n_features
        self.reference = None
        self.occupancy = np.zeros((S, M))
        self.first = np.zeros((S, M, d))
        self.second = np.zeros((S, M, d, d) if self.full else (S, M, d))

    def add(self, frames, responsibilities, gamma):
        if self.reference is None:
            self.reference = frames.mean(axis=0)
        F, S, M = responsibilities.shape
        d = frames.shape[1]
        weights = (gamma[..., None] * responsibilities).reshape(F, S * M)   # (F, S*M)
        centred = frames - self.reference
        if self.full:
            products = (centred[:, :, None] * centred[:, None, :]).reshape(F, d * d)
        else:
            products = centred * centred
        # Three matrix products over the frames: the whole E-step's sums.
        self.occupancy += weights.sum(axis=0).reshape(S, M)
        self.first += (weights.T @ centred).reshape(S, M, d)
        self.second += (weights.T @ products).reshape(self.second.shape)


def update_mixtures(stats: MixtureStatistics, weights, means, covars, *, covariance_type: str,
                    min_covar: float, centre_on_previous: bool = False):
    """The M-step for the mixtures: new (weights, means, covars).

    Components (or whole states) that received no frames keep their previous
    parameters. The covariances are centred on the new means (maximum
    likelihood) or, with ``centre_on_previous``, on ``means`` (hmmlearn
    0.3's GMMHMM), and floored at ``min_covar``.
    """
    occupancy = stats.occupancy
    visited = occupancy > MIN_OCCUPANCY                                 # (S, M)
    state_occupancy = occupancy.sum(axis=1)
    state_visited = state_occupancy > MIN_OCCUPANCY
    safe_state = np.where(state_visited, state_occupancy, 1.0)[:, None]
    new_weights = np.where(state_visited[:, None], occupancy / safe_state, weights)
    safe = np.where(visited, occupancy, 1.0)
    mean_offset = stats.first / safe[..., None]                         # new mean - reference
    new_means = np.where(visited[..., None], stats.reference + mean_offset, means)
    # sum_f g (x - c)(x - c)^T / occ with c the centre, all about the reference.
    c = (means - stats.reference) if centre_on_previous else mean_offset
    full = covariance_type == "full"
    if full:
        outer = lambda a, b: a[..., :, None] * b[..., None, :]  # noqa: E731
        new_covars = (stats.second / safe[..., None, None] - outer(c, mean_offset)
                      - outer(mean_offset, c) + outer(c, c))
    else:
        new_covars = stats.second / safe[..., None] - 2.0 * c * mean_offset + c * c
    keep = visited[..., None, None] if full else visited[..., None]
    new_covars = floor_covariances(np.where(keep, new_covars, covars), min_covar, covariance_type)
    return new_weights, new_means, new_covars
