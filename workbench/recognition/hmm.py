"""Hidden Markov models with Gaussian-mixture emissions, vectorised in numpy.

The paper (section 4.1, equation 2) gives every gesture its own HMM: 3 hidden
states, each emitting through a 3-component Gaussian mixture with a full
covariance, trained by Baum-Welch and scored by the Forward algorithm.

The parts, as hmmlearn divides them: this module holds the model and the EM
core (the Markov chain's statistics and M-step, the training loop);
:mod:`~workbench.recognition.emissions` the mixture densities, the covariance
floor and the mixture M-step; :mod:`~workbench.recognition.forward` the
Forward and Backward recursions; :mod:`~workbench.recognition.initialization`
the starting point; :mod:`~workbench.recognition.model_bank` scoring many
models at once. After spline resampling every training sequence has the same
length, so the E-step runs the recursions once over time for a whole batch
``(n_sequences, n_frames, n_features)``. The covariance floor is applied
inside every M-step, and degenerate input (a constant axis, identical copies,
a state or component no frame visits) never turns into NaN: unvisited parts
keep their previous parameters.

Glossary (shapes)
-----------------
N  number of sequences in a batch;   T  frames per sequence
S  ``n_states``;   M  ``n_mix``;   d  ``n_features``
startprob_ (S,), transmat_ (S, S), weights_ (S, M), means_ (S, M, d),
covars_ (S, M, d, d) for "full" or (S, M, d) for "diag".
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from workbench.checks import NotFittedError
from workbench.recognition.emissions import (COVARIANCE_TYPES, MixtureStatistics,
                                             component_log_densities, emission_terms,
                                             floor_covariances, mixture_log_likelihood,
                                             update_mixtures)
from workbench.recognition.forward import (forward_scores, log_backward, log_forward, logsumexp,
                                           scaled_backward, scaled_forward)
from workbench.recognition.initialization import initial_chain, initial_mixtures
from workbench.recognition.model_bank import ModelBank, score_models
from workbench.recognition.sequences import as_batches

__all__ = ["GaussianMixtureHMM", "ModelBank", "score_models", "TOPOLOGIES", "COVARIANCE_TYPES"]

TOPOLOGIES = ("ergodic", "left-right")
# Below this many expected transitions a state's row keeps its probabilities.
_MIN_OCCUPANCY = 1e-10


class GaussianMixtureHMM:
    """An HMM whose states emit through Gaussian mixtures (scikit-learn style).

    Parameters
    ----------
    n_states : int
        Hidden states (the paper: 3).
    n_mix : int
        Gaussian components per state (the paper: 3).
    covariance_type : {"full", "diag"}
        Full covariance matrices (the paper's U_im) or diagonal ones.
    n_iter : int
        Maximum Baum-Welch iterations.
    tol : float
        Stop when the total log-likelihood gains less than this in one iteration.
    topology : {"ergodic", "left-right"}
        "ergodic" (every transition allowed; the paper does not restrict them)
        or "left-right" (a state may only stay or move to the next one; starts
        in the first state). Transitions that start at zero stay zero.
    min_covar : float
        Floor on the variances (diag) or on the eigenvalues (full) of every
        covariance, applied at initialisation and inside every M-step. It only
        changes a covariance whose variance would fall below it.
    covariance_center : {"updated", "previous"}
        Centre the covariance update on the means of this M-step ("updated":
        textbook maximum likelihood) or on the means of the E-step
        ("previous": what hmmlearn 0.3's GMMHMM does; kept so that the two can
        be compared iteration by iteration). Both never decrease the likelihood.
    init_params : str
        Which parameters ``fit`` initialises from the data: any of "s"
        (startprob_), "t" (transmat_), "m" (means_), "c" (covars_),
        "w" (weights_). Parameters left out must be set as attributes
        before ``fit`` (see :meth:`from_parameters`).
    random_state : int or None
        Seed for the small jitter that separates mixture components of a
        state whose frames are all identical.

    Attributes
    ----------
    startprob_ : array, shape (S,)
    transmat_ : array, shape (S, S)
    weights_ : array, shape (S, M)
    means_ : array, shape (S, M, d)
    covars_ : array, shape (S, M, d, d) or (S, M, d)
    history_ : list of float
        Total log-likelihood of the training data under the parameters at the
        start of each Baum-Welch iteration (as hmmlearn's ``monitor_.history``).
    n_iter_ : int
        Iterations run.
    converged_ : bool
        Whether the gain fell below ``tol`` before ``n_iter``.
    """

    def __init__(self, n_states: int = 3, n_mix: int = 3, covariance_type: str = "full", *,
                 n_iter: int = 20, tol: float = 1e-2, topology: str = "ergodic",
                 min_covar: float = 1e-3, covariance_center: str = "updated",
                 init_params: str = "stmcw", random_state: int | None = 0):
        self.n_states = n_states
        self.n_mix = n_mix
        self.covariance_type = covariance_type
        self.n_iter = n_iter
        self.tol = tol
        self.topology = topology
        self.min_covar = min_covar
        self.covariance_center = covariance_center
        self.init_params = init_params
        self.random_state = random_state

    # ------------------------------------------------------------------ set-up
    @classmethod
    def from_parameters(cls, startprob, transmat, weights, means, covars, **kwargs):
        """A model with the given parameters (``init_params=""``): ready to
        score, or to ``fit`` starting from exactly these parameters."""
        covars = np.asarray(covars, dtype=np.float64)
        means = np.asarray(means, dtype=np.float64)
        kwargs.setdefault("covariance_type", "full" if covars.ndim == 4 else "diag")
        model = cls(n_states=means.shape[0], n_mix=means.shape[1], init_params="", **kwargs)
        model.startprob_ = np.array(startprob, dtype=np.float64)
        model.transmat_ = np.array(transmat, dtype=np.float64)
        model.weights_ = np.array(weights, dtype=np.float64)
        model.means_ = means.copy()
        model.covars_ = covars.copy()
        model._check_parameters()
        return model

    def _validate_settings(self):
        if self.covariance_type not in COVARIANCE_TYPES:
            raise ValueError(f"covariance_type must be one of {COVARIANCE_TYPES}, "
                             f"got {self.covariance_type!r}")
        if self.topology not in TOPOLOGIES:
            raise ValueError(f"topology must be one of {TOPOLOGIES}, got {self.topology!r}")
        if self.covariance_center not in ("updated", "previous"):
            raise ValueError("covariance_center must be 'updated' or 'previous', "
                             f"got {self.covariance_center!r}")
        if int(self.n_states) < 1 or int(self.n_mix) < 1:
            raise ValueError(f"n_states and n_mix must be >= 1, got {self.n_states}, {self.n_mix}")
        if self.min_covar < 0:
            raise ValueError(f"min_covar must be >= 0, got {self.min_covar}")
        unknown = set(self.init_params) - set("stmcw")
        if unknown:
            raise ValueError(f"init_params may contain only 's', 't', 'm', 'c', 'w'; got {sorted(unknown)}")

    def _check_parameters(self):
        S, M = self.n_states, self.n_mix
        names = ("startprob_", "transmat_", "weights_", "means_", "covars_")
        missing = [name for name in names if not hasattr(self, name)]
        if missing:
            raise NotFittedError(f"model is not fitted: missing {', '.join(missing)}")
        d = self.means_.shape[-1]
        expected = {"startprob_": (S,), "transmat_": (S, S), "weights_": (S, M),
                    "means_": (S, M, d),
                    "covars_": (S, M, d, d) if self.covariance_type == "full" else (S, M, d)}
        for name, shape in expected.items():
            value = getattr(self, name)
            if value.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} contains NaN or infinite values")
        for name, value, axis in (("startprob_", self.startprob_, 0),
                                  ("transmat_", self.transmat_, 1),
                                  ("weights_", self.weights_, 1)):
            if np.any(value < 0) or not np.allclose(value.sum(axis=axis), 1.0):
                raise ValueError(f"{name} must be non-negative and sum to 1 along axis {axis}")

    @property
    def n_features(self) -> int:
        return int(self.means_.shape[-1])

    # ------------------------------------------------------------- emissions
    def _frame_log_likelihood(self, batch, *, responsibilities: bool = False):
        """log b_i(o_t) (N, T, S) for batch (N, T, d); with ``responsibilities``
        also each component's share inside its state (N*T, S, M)."""
        N, T, d = batch.shape
        if d != self.n_features:
            raise ValueError(f"sequences have {d} features, the model has {self.n_features}")
        terms = emission_terms(self.weights_, self.means_, self.covars_, self.covariance_type)
        components = component_log_densities(batch.reshape(N * T, d), terms)
        if not responsibilities:
            return mixture_log_likelihood(components).reshape(N, T, self.n_states)
        log_b, shares = mixture_log_likelihood(components, responsibilities=True)
        return log_b.reshape(N, T, self.n_states), shares

    # ---------------------------------------------------------------- scoring
    def score_batch(self, X) -> np.ndarray:
        """log P(O | lambda) of every sequence.

        Parameters
        ----------
        X : array, shape (N, T, d), or a list of (T_k, d) arrays

        Returns
        -------
        array, shape (N,)
            In the order given.
        """
        self._check_parameters()
        if isinstance(X, np.ndarray) and X.ndim == 3:
            log_b = self._frame_log_likelihood(as_batches(X)[0])
            return forward_scores(self.startprob_, self.transmat_, log_b)
        sequences = [X] if isinstance(X, np.ndarray) and X.ndim == 2 else list(X)
        return np.array([self.score_batch(as_batches([seq])[0])[0] for seq in sequences])

    def score(self, sequence) -> float:
        """log P(O | lambda) of one sequence (T, d), by the Forward algorithm."""
        return float(self.score_batch(as_batches([sequence])[0])[0])

    def forward_lattice(self, sequence) -> np.ndarray:
        """The Forward lattice log alpha_t(i) = log P(o_1..o_t, q_t = i | lambda).

        Parameters
        ----------
        sequence : array, shape (T, d)

        Returns
        -------
        array, shape (T, S)
            ``logsumexp(lattice[-1])`` is :meth:`score`.
        """
        self._check_parameters()
        log_b = self._frame_log_likelihood(as_batches([sequence])[0])
        return log_forward(self.startprob_, self.transmat_, log_b)[0]

    def posteriors(self, sequence) -> np.ndarray:
        """State posteriors gamma_t(i) = P(q_t = i | O, lambda), shape (T, S)."""
        self._check_parameters()
        log_b = self._frame_log_likelihood(as_batches([sequence])[0])
        log_gamma = (log_forward(self.startprob_, self.transmat_, log_b)
                     + log_backward(self.transmat_, log_b))
        return np.exp(log_gamma - logsumexp(log_gamma, axis=2)[..., None])[0]

    def decode(self, sequence) -> tuple[float, np.ndarray]:
        """Viterbi: the most likely state path.

        Returns
        -------
        log_probability : float
            log P(O, Q* | lambda) of the best path.
        states : array of int, shape (T,)
        """
        self._check_parameters()
        log_b = self._frame_log_likelihood(as_batches([sequence])[0])
        log_b = log_b[0]
        T, S = log_b.shape
        with np.errstate(divide="ignore"):
            log_A = np.log(self.transmat_)
            delta = np.log(self.startprob_) + log_b[0]
        back = np.zeros((T, S), dtype=np.int64)
        for t in range(1, T):
            candidates = delta[:, None] + log_A          # (from, to)
            back[t] = np.argmax(candidates, axis=0)
            delta = candidates[back[t], np.arange(S)] + log_b[t]
        states = np.empty(T, dtype=np.int64)
        states[-1] = int(np.argmax(delta))
        for t in range(T - 1, 0, -1):
            states[t - 1] = back[t, states[t]]
        return float(delta[states[-1]]), states

    def predict(self, sequence) -> np.ndarray:
        """The Viterbi state path, shape (T,)."""
        return self.decode(sequence)[1]

    # -------------------------------------------------------------- training
    def _initialise(self, batches):
        """Data-driven start (see :mod:`~workbench.recognition.initialization`)
        of the parameters named in ``init_params``."""
        startprob, transmat = initial_chain(
            self.n_states, self.topology, np.mean([batch.shape[1] for batch in batches]))
        if "s" in self.init_params:
            self.startprob_ = startprob
        if "t" in self.init_params:
            self.transmat_ = transmat
        if "w" in self.init_params:
            self.weights_ = np.full((self.n_states, self.n_mix), 1.0 / self.n_mix)
        if set("mc") & set(self.init_params):
            means, covars = initial_mixtures(batches, self.n_states, self.n_mix,
                                             self.covariance_type, self.min_covar,
                                             np.random.default_rng(self.random_state))
            if "m" in self.init_params:
                self.means_ = means
            if "c" in self.init_params:
                self.covars_ = covars

    def _chain_posteriors(self, log_b):
        """gamma (N, T, S), expected transitions (S, S) and log P (N,) of one
        batch: scaled recursions, or log space when they under- or overflow.
        Runs inside ``fit``'s ``np.errstate(under="ignore")``."""
        N, T, S = log_b.shape
        forward = scaled_forward(self.startprob_, self.transmat_, log_b)
        backward = None if forward is None else scaled_backward(self.transmat_, forward[2],
                                                                forward[1])
        if backward is not None:
            alpha, _, _, log_p = forward
            beta, right = backward
            gamma = alpha * beta                                         # (T, N, S)
            trans = self.transmat_ * (alpha[:-1].reshape(-1, S).T @ right[1:].reshape(-1, S))
            return np.ascontiguousarray(gamma.transpose(1, 0, 2)), trans, log_p
        log_alpha = log_forward(self.startprob_, self.transmat_, log_b)
        log_beta = log_backward(self.transmat_, log_b)
        log_p = logsumexp(log_alpha[:, -1], axis=1)
        log_gamma = log_alpha + log_beta
        log_gamma -= logsumexp(log_gamma, axis=2)[..., None]
        trans = np.zeros((S, S))
        with np.errstate(divide="ignore"):  # log 0 of the transitions a topology forbids
            gamma = np.exp(log_gamma)
            if T > 1:
                trans = _expected_transitions(log_alpha, log_b + log_beta, log_p,
                                              self.transmat_, np.log(self.transmat_))
        return gamma, trans, log_p

    def _estep(self, batches):
        """Sufficient statistics over all batches and the total log-likelihood."""
        S = self.n_states
        start = np.zeros(S)
        trans = np.zeros((S, S))
        mixtures = MixtureStatistics(S, self.n_mix, self.n_features, self.covariance_type)
        total = 0.0
        for batch in batches:
            N, T, d = batch.shape
            log_b, shares = self._frame_log_likelihood(batch, responsibilities=True)
            gamma, batch_trans, log_p = self._chain_posteriors(log_b)
            total += float(log_p.sum())
            start += gamma[:, 0].sum(axis=0)
            trans += batch_trans
            mixtures.add(batch.reshape(N * T, d), shares, gamma.reshape(N * T, S))
        return start, trans, mixtures, total

    def _mstep(self, start, trans, mixtures):
        # Start and transition probabilities; zeros stay zero (left-right).
        self.startprob_ = start / start.sum()
        trans = np.where(self.transmat_ == 0.0, 0.0, trans)
        row_sums = trans.sum(axis=1, keepdims=True)
        self.transmat_ = np.where(row_sums > _MIN_OCCUPANCY,
                                  trans / np.where(row_sums > 0, row_sums, 1.0), self.transmat_)
        self.weights_, self.means_, self.covars_ = update_mixtures(
            mixtures, self.weights_, self.means_, self.covars_,
            covariance_type=self.covariance_type, min_covar=self.min_covar,
            center_on_previous=self.covariance_center == "previous")

    def fit(self, X, on_iteration: Callable[[int, float], None] | None = None):
        """Baum-Welch (EM) training.

        Parameters
        ----------
        X : array, shape (N, T, d), or a list of (T_k, d) arrays
            Sequences of equal length are processed together in one batch.
        on_iteration : callable(iteration, log_likelihood), optional
            Called after every iteration with the log-likelihood at its start.

        Returns
        -------
        self
        """
        self._validate_settings()
        batches = as_batches(X)
        widths = {batch.shape[2] for batch in batches}
        if len(widths) != 1:
            raise ValueError(f"sequences have different numbers of features: {sorted(widths)}")
        self._initialise(batches)
        self._check_parameters()
        if self.n_features != batches[0].shape[2]:
            raise ValueError(f"sequences have {batches[0].shape[2]} features, "
                             f"the initial parameters {self.n_features}")
        self.covars_ = floor_covariances(self.covars_, self.min_covar, self.covariance_type)
        self.history_ = []
        self.converged_ = False
        self.n_iter_ = 0
        for iteration in range(int(self.n_iter)):
            # Probabilities far from a state underflow to 0 by design: training must not
            # depend on the caller's floating-point settings (np.seterr(all="raise")).
            with np.errstate(under="ignore"):
                *stats, log_likelihood = self._estep(batches)
                self._mstep(*stats)
            self.history_.append(log_likelihood)
            self.n_iter_ = iteration + 1
            if on_iteration is not None:
                on_iteration(iteration, log_likelihood)
            if len(self.history_) >= 2 and self.history_[-1] - self.history_[-2] < self.tol:
                self.converged_ = True
                break
        return self

    # ------------------------------------------------------------ persistence
    def get_parameters(self) -> dict[str, np.ndarray]:
        """The learned parameters as plain arrays (for NPZ/JSON files)."""
        self._check_parameters()
        return {name: getattr(self, name + "_").copy()
                for name in ("startprob", "transmat", "weights", "means", "covars")}

    def __repr__(self):
        return (f"GaussianMixtureHMM(n_states={self.n_states}, n_mix={self.n_mix}, "
                f"covariance_type={self.covariance_type!r}, topology={self.topology!r})")



def _expected_transitions(log_alpha, log_b_beta, log_p, transmat, log_A):
    """sum over sequences and t of xi_t(i, j), shape (S, S).

    xi_t(i, j) = alpha_t(i) A_ij b_{t+1}(j) beta_{t+1}(j) / P. With per-(n, t)
    shifts m1 = max_i log alpha_t(i) and m2 = max_j log(b beta)_{t+1}(j) it is
    u_i A_ij v_j w with u, v <= 1 and w = exp(m1 + m2 - log P), so the sum is
    one matrix product instead of an exponential over (N, T-1, S, S). When w
    would overflow (the best forward and backward states far apart), the
    exact log-space sum is used instead.
    """
    left = log_alpha[:, :-1]                                        # (N, T-1, S)
    right = log_b_beta[:, 1:]
    m1 = left.max(axis=2, keepdims=True)
    m2 = right.max(axis=2, keepdims=True)
    log_w = (m1 + m2)[..., 0] - log_p[:, None]                      # (N, T-1)
    finite = np.isfinite(m1[..., 0]) & np.isfinite(m2[..., 0])
    if np.all(finite) and log_w.max() < 600.0:
        S = left.shape[2]
        u = np.exp(left - m1) * np.exp(log_w)[..., None]
        v = np.exp(right - m2)
        return transmat * (u.reshape(-1, S).T @ v.reshape(-1, S))
    log_xi = left[..., :, None] + log_A + right[..., None, :] - log_p[:, None, None, None]
    return np.exp(log_xi).sum(axis=(0, 1))
