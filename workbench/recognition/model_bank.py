"""Many fitted HMMs scored together: one batched Forward pass per group of
models with the same shapes (n_states, n_mix, covariance_type).

This is what recognition does (one gesture against every gesture's HMM):
stacking turns K small recursions into one over (K, N, S), and the emission
constants (Cholesky factors, log determinants) are computed once here instead
of at every call. The emission maths and the Forward pass are the models'
own (:mod:`~workbench.recognition.emissions`, :mod:`~workbench.recognition.forward`).
"""

from __future__ import annotations

import numpy as np

from workbench.recognition.emissions import (EmissionTerms, component_log_densities,
                                             emission_terms, mixture_log_likelihood)
from workbench.recognition.forward import forward_scores
from workbench.recognition.sequences import as_batches

__all__ = ["ModelBank", "score_models"]


class ModelBank:
    """Fitted models stacked for batched scoring. The models must not change afterwards.

    Parameters
    ----------
    models : sequence of fitted GaussianMixtureHMM
    """

    def __init__(self, models):
        self.n_models = len(models)
        if self.n_models == 0:
            raise ValueError("a model bank needs at least one model")
        widths = set()
        grouped: dict[tuple, list[int]] = {}
        for index, model in enumerate(models):
            model._check_parameters()
            widths.add(model.n_features)
            grouped.setdefault((model.n_states, model.n_mix, model.covariance_type), []).append(index)
        if len(widths) != 1:
            raise ValueError(f"models have different numbers of features: {sorted(widths)}")
        self.n_features = widths.pop()
        self.groups = []
        for (S, M, covariance_type), indices in grouped.items():
            chunk = [models[i] for i in indices]
            stack = {name: np.stack([getattr(m, name) for m in chunk])
                     for name in ("startprob_", "transmat_", "weights_", "means_", "covars_")}
            terms = emission_terms(stack["weights_"], stack["means_"], stack["covars_"],
                                   covariance_type)
            self.groups.append(dict(indices=np.array(indices), S=S, M=M, terms=terms,
                                    startprob=stack["startprob_"], transmat=stack["transmat_"]))

    def score(self, X, *, max_cells: int = 2_000_000, end_in_last_state: bool = False) -> np.ndarray:
        """log P(O | lambda_k) of every sequence under every model.

        Parameters
        ----------
        X : array, shape (N, T, d), or one sequence (T, d)
        max_cells : int
            Bound on the emission work array held at once (K * N * T * S * M * d).
        end_in_last_state : bool
            Count only paths ending in each model's last state (see
            :func:`~workbench.recognition.forward.forward_scores`).

        Returns
        -------
        array, shape (K, N)
            Equal to ``[m.score_batch(X) for m in models]``.
        """
        X = as_batches(X if isinstance(X, np.ndarray) and X.ndim == 3 else [X])[0]
        N, T, d = X.shape
        if d != self.n_features:
            raise ValueError(f"sequences have {d} features, the models {self.n_features}")
        frames = X.reshape(N * T, d)
        out = np.empty((self.n_models, N))
        for g in self.groups:
            S, M, terms = g["S"], g["M"], g["terms"]
            per_model = max(1, int(max_cells // max(N * T * S * M * d, 1)))
            for start in range(0, len(g["indices"]), per_model):
                part = slice(start, start + per_model)
                chunk = EmissionTerms(terms.full, terms.whitening[part],
                                      terms.whitened_means[part], terms.constants[part])
                components = component_log_densities(frames, chunk)       # (K, F, S, M)
                log_b = mixture_log_likelihood(components).reshape(-1, N, T, S)
                out[g["indices"][part]] = forward_scores(g["startprob"][part],
                                                         g["transmat"][part], log_b,
                                                         end_in_last_state=end_in_last_state)
        return out


    def score_paired(self, x, own, *, end_in_last_state: bool = False) -> np.ndarray:
        """Every model on one sequence x (T, d), and model k on its own
        sequence own[k] (own: (K, T, d)), in one Forward pass.

        Returns
        -------
        array, shape (K, 2)
            Column 0: log P(x | lambda_k); column 1: log P(own[k] | lambda_k).
            Needs models of one shape (one group); others raise ValueError.
        """
        if len(self.groups) != 1:
            raise ValueError("score_paired needs models of one shape (pad them to one size)")
        g = self.groups[0]
        x = np.asarray(x, dtype=np.float64)
        own = np.asarray(own, dtype=np.float64)
        K, S, M, terms = self.n_models, g["S"], g["M"], g["terms"]
        T, d = x.shape
        if own.shape != (K, T, d):
            raise ValueError(f"own must have shape {(K, T, d)}, got {own.shape}")
        shared = mixture_log_likelihood(component_log_densities(x, terms))      # (K, T, S)
        if terms.full:
            # z = L^-1 o - L^-1 mu, model k's factors on its own frames only
            flat = terms.whitening.reshape(K, S * M * d, d)
            projected = (own @ np.swapaxes(flat, 1, 2)).reshape(K, T, S, M, d)
            projected -= terms.whitened_means[:, None]
            mahalanobis = np.einsum("ktsmi,ktsmi->ktsm", projected, projected)
        else:
            precision = (terms.whitening ** 2).reshape(K, S * M, d)
            weighted = (terms.whitening * terms.whitened_means).reshape(K, S * M, d)
            means = (terms.whitened_means ** 2).sum(axis=-1).reshape(K, 1, S * M)
            flat = ((own * own) @ np.swapaxes(precision, 1, 2)
                    - 2.0 * (own @ np.swapaxes(weighted, 1, 2)) + means)
            mahalanobis = np.maximum(flat, 0.0).reshape(K, T, S, M)
        paired = mixture_log_likelihood(terms.constants[:, None] - 0.5 * mahalanobis)  # (K, T, S)
        log_b = np.stack([shared, paired], axis=1)                               # (K, 2, T, S)
        out = np.empty((K, 2))
        out[g["indices"]] = forward_scores(g["startprob"], g["transmat"], log_b,
                                           end_in_last_state=end_in_last_state)
        return out


def score_models(models, X, *, max_cells: int = 2_000_000) -> np.ndarray:
    """``ModelBank(models).score(X)``: shape (K, N), every model's Forward
    log-likelihood of every sequence of X (N, T, d)."""
    return ModelBank(models).score(X, max_cells=max_cells)
