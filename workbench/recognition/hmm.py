"""Hidden Markov models with Gaussian-mixture emissions, vectorised in numpy.

The paper (section 4.1, equation 2) gives every gesture its own HMM: 3 hidden
states, each emitting through a 3-component Gaussian mixture with a full
covariance, trained by Baum-Welch and scored by the Forward algorithm.

Why this is written here rather than taken from hmmlearn
--------------------------------------------------------
- After spline resampling every training sequence has the same length. The
  E-step here runs the forward and backward recursions once over time for a
  whole batch ``(n_sequences, n_frames, n_features)``; hmmlearn loops over the
  sequences in Python and recomputes every emission density per sequence.
  ``workbench bench`` measures the difference against hmmlearn in one process.
- The forward lattice (log alpha) is public (:meth:`forward_lattice`): the
  JupyterLab tutorial draws it.
- The covariance floor is applied inside every M-step (hmmlearn's GMMHMM uses
  ``min_covar`` only when it initialises), and degenerate input (a constant
  axis, identical copies, a state or component no frame visits) never turns
  into NaN: unvisited parts keep their previous parameters.
hmmlearn is used only by the tests, as the oracle for the Forward
log-likelihood and the per-iteration Baum-Welch log-likelihood.

Glossary (shapes)
-----------------
N  number of sequences in a batch;   T  frames per sequence
S  ``n_states``;   M  ``n_mix``;   d  ``n_features``
startprob_ (S,), transmat_ (S, S), weights_ (S, M), means_ (S, M, d),
covars_ (S, M, d, d) for "full" or (S, M, d) for "diag".

Numerical notes
---------------
All probabilities are kept as logarithms. A recursion step
``log sum_i exp(a_i) A_ij`` is computed as ``m + log(exp(a - m) @ A)`` with
``m = max_i a_i`` per sequence, so it is one matrix product per time step;
states whose forward mass is below about 1e-308 of the best state's count as
zero in that product (their contribution is below double precision anyway).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["GaussianMixtureHMM", "ModelBank", "score_models", "TOPOLOGIES", "COVARIANCE_TYPES"]

TOPOLOGIES = ("ergodic", "left-right")
COVARIANCE_TYPES = ("full", "diag")
_LOG_2PI = np.log(2.0 * np.pi)
# Below this many (soft) frames a state or mixture component counts as
# unvisited and keeps its previous parameters instead of dividing by ~0.
_MIN_OCCUPANCY = 1e-10


def _log_matmul_exp(log_x, matrix):
    """``log(exp(log_x) @ matrix)`` for log_x (N, S) and a non-negative matrix (S, S)."""
    shift = log_x.max(axis=1, keepdims=True)
    shift = np.where(np.isfinite(shift), shift, 0.0)
    with np.errstate(divide="ignore", under="ignore"):
        return np.log(np.exp(log_x - shift) @ matrix) + shift


def _logsumexp(values, axis):
    shift = values.max(axis=axis, keepdims=True)
    shift = np.where(np.isfinite(shift), shift, 0.0)
    with np.errstate(divide="ignore", under="ignore"):
        total = np.log(np.exp(values - shift).sum(axis=axis, keepdims=True)) + shift
    return np.squeeze(total, axis=axis)


def _as_batches(X) -> list[np.ndarray]:
    """Sequences as a list of (N_k, T_k, d) float arrays, one per distinct length."""
    if isinstance(X, np.ndarray) and X.ndim == 3:
        batches = [np.asarray(X, dtype=np.float64)]
    else:
        if isinstance(X, np.ndarray) and X.ndim == 2:
            X = [X]
        sequences = [np.asarray(seq, dtype=np.float64) for seq in X]
        if not sequences:
            raise ValueError("no sequences given: need at least one (n_frames, n_features) array")
        for index, seq in enumerate(sequences):
            if seq.ndim != 2:
                raise ValueError(
                    f"sequence {index} must be 2-D (n_frames, n_features), got shape {seq.shape}")
        by_length: dict[int, list[np.ndarray]] = {}
        for seq in sequences:
            by_length.setdefault(seq.shape[0], []).append(seq)
        widths = {seq.shape[1] for seq in sequences}
        if len(widths) != 1:
            raise ValueError(f"sequences have different numbers of features: {sorted(widths)}")
        batches = [np.stack(group) for _, group in sorted(by_length.items())]
    for batch in batches:
        if batch.shape[0] == 0 or batch.shape[1] == 0 or batch.shape[2] == 0:
            raise ValueError(f"empty sequence batch of shape {batch.shape}")
        if not np.all(np.isfinite(batch)):
            raise ValueError("sequences contain NaN or infinite values")
    return batches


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
    covariance_centre : {"updated", "previous"}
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
                 min_covar: float = 1e-3, covariance_centre: str = "updated",
                 init_params: str = "stmcw", random_state: int | None = 0):
        self.n_states = n_states
        self.n_mix = n_mix
        self.covariance_type = covariance_type
        self.n_iter = n_iter
        self.tol = tol
        self.topology = topology
        self.min_covar = min_covar
        self.covariance_centre = covariance_centre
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
        if self.covariance_centre not in ("updated", "previous"):
            raise ValueError("covariance_centre must be 'updated' or 'previous', "
                             f"got {self.covariance_centre!r}")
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
            raise ValueError(f"model is not fitted: missing {', '.join(missing)}")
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
    def _emission_terms(self):
        """Per-component constants: (whitening (S,M,d,d) or inverse std (S,M,d),
        log normaliser + log weight (S,M))."""
        d = self.n_features
        with np.errstate(divide="ignore"):
            log_weights = np.log(self.weights_)
        if self.covariance_type == "full":
            cholesky = np.linalg.cholesky(self.covars_)
            eye = np.broadcast_to(np.eye(d), cholesky.shape)
            whitening = np.linalg.solve(cholesky, eye)  # L^-1, so z = L^-1 (x - mu)
            log_det = 2.0 * np.log(np.diagonal(cholesky, axis1=-2, axis2=-1)).sum(axis=-1)
        else:
            whitening = 1.0 / np.sqrt(self.covars_)
            log_det = np.log(self.covars_).sum(axis=-1)
        return whitening, log_weights - 0.5 * (d * _LOG_2PI + log_det)

    def _component_log_densities(self, frames):
        """Weighted log densities log(c_im N(o | mu_im, U_im)) for frames (F, d) -> (F, S, M)."""
        whitening, constants = self._emission_terms()
        if self.covariance_type == "full":
            # One einsum for every state and component: z = L^-1 o - L^-1 mu.
            projected = np.einsum("fj,smij->fsmi", frames, whitening)
            projected -= np.einsum("smij,smj->smi", whitening, self.means_)
        else:
            projected = (frames[:, None, None, :] - self.means_) * whitening
        mahalanobis = np.einsum("fsmi,fsmi->fsm", projected, projected)
        return constants - 0.5 * mahalanobis

    def _frame_log_likelihood(self, batch):
        """log P(o_t | state) for batch (N, T, d): returns (N, T, S) and the
        component log densities (N*T, S, M)."""
        N, T, d = batch.shape
        if d != self.n_features:
            raise ValueError(f"sequences have {d} features, the model has {self.n_features}")
        components = self._component_log_densities(batch.reshape(N * T, d))
        return _logsumexp(components, axis=2).reshape(N, T, self.n_states), components

    # ------------------------------------------------------- forward/backward
    def _forward(self, log_b):
        """log alpha (N, T, S) from frame log-likelihoods (N, T, S)."""
        N, T, S = log_b.shape
        log_alpha = np.empty_like(log_b)
        with np.errstate(divide="ignore"):
            log_alpha[:, 0] = np.log(self.startprob_) + log_b[:, 0]
        for t in range(1, T):
            log_alpha[:, t] = _log_matmul_exp(log_alpha[:, t - 1], self.transmat_) + log_b[:, t]
        return log_alpha

    def _backward(self, log_b):
        """log beta (N, T, S)."""
        N, T, S = log_b.shape
        log_beta = np.zeros_like(log_b)
        transposed = self.transmat_.T
        for t in range(T - 2, -1, -1):
            log_beta[:, t] = _log_matmul_exp(log_b[:, t + 1] + log_beta[:, t + 1], transposed)
        return log_beta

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
            log_b, _ = self._frame_log_likelihood(np.asarray(X, dtype=np.float64))
            return _logsumexp(self._forward(log_b)[:, -1], axis=1)
        sequences = [X] if isinstance(X, np.ndarray) and X.ndim == 2 else list(X)
        return np.array([self.score_batch(_as_batches([seq])[0])[0] for seq in sequences])

    def score(self, sequence) -> float:
        """log P(O | lambda) of one sequence (T, d), by the Forward algorithm."""
        return float(self.score_batch(_as_batches([sequence])[0])[0])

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
        log_b, _ = self._frame_log_likelihood(_as_batches([sequence])[0])
        return self._forward(log_b)[0]

    def posteriors(self, sequence) -> np.ndarray:
        """State posteriors gamma_t(i) = P(q_t = i | O, lambda), shape (T, S)."""
        self._check_parameters()
        log_b, _ = self._frame_log_likelihood(_as_batches([sequence])[0])
        log_alpha, log_beta = self._forward(log_b), self._backward(log_b)
        log_gamma = log_alpha + log_beta
        return np.exp(log_gamma - _logsumexp(log_gamma, axis=2)[..., None])[0]

    def decode(self, sequence) -> tuple[float, np.ndarray]:
        """Viterbi: the most likely state path.

        Returns
        -------
        log_probability : float
            log P(O, Q* | lambda) of the best path.
        states : array of int, shape (T,)
        """
        self._check_parameters()
        log_b, _ = self._frame_log_likelihood(_as_batches([sequence])[0])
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
        """Data-driven start: state i takes the i-th equal slice of every
        sequence in time, and its mixture components split those frames along
        their main axis (a few k-means steps)."""
        S, M = self.n_states, self.n_mix
        d = batches[0].shape[2]
        rng = np.random.default_rng(self.random_state)
        if "s" in self.init_params:
            self.startprob_ = (np.full(S, 1.0 / S) if self.topology == "ergodic"
                               else np.eye(S)[0])
        if "t" in self.init_params:
            mean_length = np.mean([batch.shape[1] for batch in batches])
            stay = float(np.clip(1.0 - S / max(mean_length, 1.0), 0.5, 0.95))
            if self.topology == "ergodic":
                transmat = np.full((S, S), (1.0 - stay) / max(S - 1, 1))
                np.fill_diagonal(transmat, stay if S > 1 else 1.0)
            else:
                transmat = np.diag(np.full(S, stay)) + np.diag(np.full(S - 1, 1.0 - stay), 1)
                transmat[-1, -1] = 1.0
            self.transmat_ = transmat
        if "w" in self.init_params:
            self.weights_ = np.full((S, M), 1.0 / M)
        if not set("mc") & set(self.init_params):
            return
        slices = [[] for _ in range(S)]
        for batch in batches:
            T = batch.shape[1]
            edges = np.linspace(0, T, S + 1).round().astype(int)
            for state in range(S):
                lo, hi = edges[state], max(edges[state + 1], edges[state] + 1)
                slices[state].append(batch[:, min(lo, T - 1):min(hi, T)].reshape(-1, d))
        all_frames = np.concatenate([frames for group in slices for frames in group])
        overall_var = np.maximum(all_frames.var(axis=0), self.min_covar)
        means = np.empty((S, M, d))
        covars = np.empty((S, M, d, d)) if self.covariance_type == "full" else np.empty((S, M, d))
        for state in range(S):
            frames = np.concatenate(slices[state])
            centres, labels = _kmeans(frames, M, rng)
            means[state] = centres
            for component in range(M):
                members = frames[labels == component]
                if members.shape[0] < 2:
                    members = frames
                if self.covariance_type == "full":
                    cov = np.atleast_2d(np.cov(members.T, bias=True)) if members.shape[0] > 1 \
                        else np.diag(overall_var)
                    covars[state, component] = cov
                else:
                    covars[state, component] = members.var(axis=0)
        if "m" in self.init_params:
            self.means_ = means
        if "c" in self.init_params:
            self.covars_ = self._floor(covars)

    def _floor(self, covars):
        """Covariances with variances (diag) or eigenvalues (full) at least
        ``min_covar``; matrices that already satisfy it are returned unchanged."""
        floor = self.min_covar
        if self.covariance_type == "diag":
            return np.maximum(covars, floor)
        covars = 0.5 * (covars + np.swapaxes(covars, -1, -2))
        eigenvalues, eigenvectors = np.linalg.eigh(covars)
        needs = (eigenvalues < floor).any(axis=-1)
        if floor == 0.0 or not needs.any():
            return covars
        clamped = np.maximum(eigenvalues, floor)
        rebuilt = np.einsum("...ij,...j,...kj->...ik", eigenvectors, clamped, eigenvectors)
        return np.where(needs[..., None, None], rebuilt, covars)

    def _estep(self, batches):
        """Sufficient statistics over all batches and the total log-likelihood."""
        S, M = self.n_states, self.n_mix
        d = batches[0].shape[2]
        with np.errstate(divide="ignore"):
            log_A = np.log(self.transmat_)
        start = np.zeros(S)
        trans = np.zeros((S, S))
        occupancy = np.zeros((S, M))
        first = np.zeros((S, M, d))
        centre = self.means_  # previous means, for covariance_centre="previous"
        weighted_frames = []
        total = 0.0
        for batch in batches:
            N, T, _ = batch.shape
            log_b, components = self._frame_log_likelihood(batch)
            log_alpha = self._forward(log_b)
            log_beta = self._backward(log_b)
            log_p = _logsumexp(log_alpha[:, -1], axis=1)               # (N,)
            total += float(log_p.sum())
            log_gamma = log_alpha + log_beta
            log_gamma -= _logsumexp(log_gamma, axis=2)[..., None]
            with np.errstate(under="ignore"):
                gamma = np.exp(log_gamma)                               # (N, T, S)
                start += gamma[:, 0].sum(axis=0)
                if T > 1:
                    trans += _expected_transitions(log_alpha, log_b + log_beta, log_p,
                                                   self.transmat_, log_A)
                # Mixture responsibilities inside each state.
                mix = np.exp(components - _logsumexp(components, axis=2)[..., None])
            gamma_mix = gamma.reshape(N * T, S, 1) * mix                # (F, S, M)
            frames = batch.reshape(N * T, d)
            occupancy += gamma_mix.sum(axis=0)
            first += np.einsum("fsm,fd->smd", gamma_mix, frames)
            weighted_frames.append((gamma_mix, frames))
        return dict(start=start, trans=trans, occupancy=occupancy, first=first,
                    weighted_frames=weighted_frames, centre=centre), total

    def _mstep(self, stats):
        S, M = self.n_states, self.n_mix
        occupancy = stats["occupancy"]
        visited = occupancy > _MIN_OCCUPANCY                              # (S, M)
        state_occupancy = occupancy.sum(axis=1)
        state_visited = state_occupancy > _MIN_OCCUPANCY
        # Start and transition probabilities; zeros stay zero (left-right).
        self.startprob_ = stats["start"] / stats["start"].sum()
        trans = np.where(self.transmat_ == 0.0, 0.0, stats["trans"])
        row_sums = trans.sum(axis=1, keepdims=True)
        self.transmat_ = np.where(row_sums > _MIN_OCCUPANCY,
                                  trans / np.where(row_sums > 0, row_sums, 1.0), self.transmat_)
        # Mixture weights: a state nobody visits keeps its weights.
        safe_state = np.where(state_visited, state_occupancy, 1.0)[:, None]
        self.weights_ = np.where(state_visited[:, None], occupancy / safe_state, self.weights_)
        new_means = np.where(visited[..., None],
                             stats["first"] / np.where(visited, occupancy, 1.0)[..., None],
                             self.means_)
        centre = new_means if self.covariance_centre == "updated" else stats["centre"]
        full = self.covariance_type == "full"
        second = np.zeros_like(self.covars_)
        for gamma_mix, frames in stats["weighted_frames"]:
            centred = frames[:, None, None, :] - centre                  # (F, S, M, d)
            if full:
                second += np.einsum("fsm,fsmi,fsmj->smij", gamma_mix, centred, centred)
            else:
                second += np.einsum("fsm,fsmi->smi", gamma_mix, centred * centred)
        safe = np.where(visited, occupancy, 1.0)
        covars = second / (safe[..., None, None] if full else safe[..., None])
        keep = visited[..., None, None] if full else visited[..., None]
        self.means_ = new_means
        self.covars_ = self._floor(np.where(keep, covars, self.covars_))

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
        batches = _as_batches(X)
        widths = {batch.shape[2] for batch in batches}
        if len(widths) != 1:
            raise ValueError(f"sequences have different numbers of features: {sorted(widths)}")
        self._initialise(batches)
        self._check_parameters()
        if self.n_features != batches[0].shape[2]:
            raise ValueError(f"sequences have {batches[0].shape[2]} features, "
                             f"the initial parameters {self.n_features}")
        self.covars_ = self._floor(self.covars_)
        self.history_ = []
        self.converged_ = False
        self.n_iter_ = 0
        for iteration in range(int(self.n_iter)):
            stats, log_likelihood = self._estep(batches)
            self._mstep(stats)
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


def _kmeans(frames, n_clusters, rng, n_steps: int = 8):
    """A small deterministic k-means: centres start at quantiles along the
    frames' main axis, then a few Lloyd steps.

    Parameters
    ----------
    frames : array, shape (F, d)

    Returns
    -------
    centres : array, shape (n_clusters, d)
    labels : array of int, shape (F,)
    """
    mean = frames.mean(axis=0)
    if n_clusters == 1:
        # What the Lloyd steps below converge to at once.
        return mean[None].copy(), np.zeros(frames.shape[0], dtype=np.int64)
    centred = frames - mean
    if centred.shape[0] > 1 and np.any(centred):
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        projection = centred @ vt[0]
    else:
        projection = np.zeros(frames.shape[0])
    order = np.argsort(projection, kind="stable")
    groups = np.array_split(order, n_clusters)
    centres = np.stack([frames[g].mean(axis=0) if g.size else mean for g in groups])
    spread = frames.std(axis=0)
    # Identical frames give identical centres; a tiny seeded jitter keeps the
    # components apart so EM can still separate them if the data allow it.
    centres = centres + rng.normal(scale=1e-6, size=centres.shape) * np.maximum(spread, 1e-3)
    labels = np.zeros(frames.shape[0], dtype=np.int64)
    for _ in range(n_steps):
        distances = ((frames[:, None, :] - centres[None]) ** 2).sum(axis=2)
        labels = np.argmin(distances, axis=1)
        counts = np.bincount(labels, minlength=n_clusters)
        sums = np.zeros_like(centres)
        np.add.at(sums, labels, frames)
        centres = np.where(counts[:, None] > 0, sums / np.maximum(counts, 1)[:, None], centres)
    return centres, labels



class ModelBank:
    """Many fitted models stacked for one batched Forward pass per group of
    models with the same shapes (n_states, n_mix, covariance_type).

    This is what recognition does (one gesture against every gesture's HMM):
    stacking turns K small recursions into one over (K, N, S), and the
    emission constants (Cholesky factors, log determinants) are computed once
    here instead of at every call. The models must not change afterwards.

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
            terms = [m._emission_terms() for m in chunk]
            with np.errstate(divide="ignore"):
                log_start = np.log(np.stack([m.startprob_ for m in chunk]))
            group = dict(
                indices=np.array(indices), S=S, M=M, full=covariance_type == "full",
                whitening=np.stack([w for w, _ in terms]),          # (K, S, M, d[, d])
                constants=np.stack([c for _, c in terms]),          # (K, S, M)
                means=np.stack([m.means_ for m in chunk]),          # (K, S, M, d)
                transmat=np.stack([m.transmat_ for m in chunk]),    # (K, S, S)
                log_start=log_start)                                # (K, S)
            if not group["full"]:
                # Diagonal Mahalanobis distances as three matrix products:
                # sum_i p_i (x_i - mu_i)^2 = x^2 . p - 2 x . (p mu) + mu^2 . p.
                precision = group["whitening"] ** 2
                group["precision"] = precision.reshape(-1, precision.shape[-1]).T
                group["weighted_means"] = (precision * group["means"]).reshape(
                    -1, precision.shape[-1]).T
                group["mean_terms"] = (precision * group["means"] ** 2).sum(axis=-1)
            self.groups.append(group)

    def score(self, X, *, max_cells: int = 2_000_000) -> np.ndarray:
        """log P(O | lambda_k) of every sequence under every model.

        Parameters
        ----------
        X : array, shape (N, T, d), or one sequence (T, d)
        max_cells : int
            Bound on the emission work array held at once (K * N * T * S * M * d).

        Returns
        -------
        array, shape (K, N)
            Equal to ``[m.score_batch(X) for m in models]``.
        """
        X = _as_batches(X if isinstance(X, np.ndarray) and X.ndim == 3 else [X])[0]
        N, T, d = X.shape
        if d != self.n_features:
            raise ValueError(f"sequences have {d} features, the models {self.n_features}")
        frames = X.reshape(N * T, d)
        out = np.empty((self.n_models, N))
        for g in self.groups:
            S, M, full = g["S"], g["M"], g["full"]
            per_model = max(1, int(max_cells // max(N * T * S * M * d * (d if full else 1), 1)))
            for start in range(0, len(g["indices"]), per_model):
                part = slice(start, start + per_model)
                whitening, means = g["whitening"][part], g["means"][part]
                K = means.shape[0]
                if full:
                    projected = np.einsum("fj,ksmij->kfsmi", frames, whitening)
                    projected -= np.einsum("ksmij,ksmj->ksmi", whitening, means)[:, None]
                    mahalanobis = np.einsum("kfsmi,kfsmi->kfsm", projected, projected)
                else:
                    columns = slice(part.start * S * M, (part.start + K) * S * M)
                    flat = ((frames ** 2) @ g["precision"][:, columns]
                            - 2.0 * (frames @ g["weighted_means"][:, columns]))
                    mahalanobis = np.maximum(
                        flat.reshape(N * T, K, S, M).transpose(1, 0, 2, 3)
                        + g["mean_terms"][part][:, None], 0.0)
                components = g["constants"][part][:, None] - 0.5 * mahalanobis
                log_b = (components[..., 0] if M == 1
                         else _logsumexp(components, axis=3)).reshape(K, N, T, S)
                transmat = g["transmat"][part]
                log_start = g["log_start"][part]
                scores = _scaled_forward(log_start, transmat, log_b)
                if scores is None:
                    scores = _log_forward(log_start, transmat, log_b)
                out[g["indices"][part]] = scores
        return out


def _log_forward(log_start, transmat, log_b):
    """Forward in log space for stacked models: log_start (K, S), transmat
    (K, S, S), log_b (K, N, T, S) -> log P (K, N)."""
    log_alpha = log_start[:, None] + log_b[:, :, 0]
    for t in range(1, log_b.shape[2]):
        shift = log_alpha.max(axis=2, keepdims=True)
        shift = np.where(np.isfinite(shift), shift, 0.0)
        with np.errstate(divide="ignore", under="ignore"):
            log_alpha = (np.log(np.matmul(np.exp(log_alpha - shift), transmat))
                         + shift + log_b[:, :, t])
    return _logsumexp(log_alpha, axis=2)


def _scaled_forward(log_start, transmat, log_b):
    """The same Forward with scaling (Rabiner): alpha normalised to sum 1 at
    every step, log P = sum of the log scales. Emissions enter as
    exp(log_b - max over states), so each step is one product and one
    normalisation (about half the work of the log-space step). Returns None
    when a scale falls under 1e-280 (all forward mass in states that explain
    the frame extremely badly); the caller then uses :func:`_log_forward`."""
    shift = log_b.max(axis=3)                                       # (K, N, T)
    if not np.all(np.isfinite(shift)):
        return None
    with np.errstate(under="ignore"):
        B = np.exp(log_b - shift[..., None])                        # (K, N, T, S), max 1
        alpha = np.exp(log_start)[:, None] * B[:, :, 0]
    T = log_b.shape[2]
    B = np.ascontiguousarray(np.moveaxis(B, 2, 0))                  # (T, K, N, S)
    scales = np.empty((T,) + alpha.shape[:2] + (1,))                # (T, K, N, 1)
    product = np.empty_like(alpha)
    with np.errstate(under="ignore", divide="ignore", invalid="ignore"):
        np.sum(alpha, axis=2, keepdims=True, out=scales[0])
        alpha /= scales[0]
        for t in range(1, T):
            np.matmul(alpha, transmat, out=product)
            np.multiply(product, B[t], out=alpha)
            np.sum(alpha, axis=2, keepdims=True, out=scales[t])
            np.divide(alpha, scales[t], out=alpha)
    # A scale that underflowed spoils every later step: check them all once.
    if not np.all(scales >= 1e-280) or not np.all(np.isfinite(scales)):
        return None
    return np.log(scales[..., 0]).sum(axis=0) + shift.sum(axis=2)


def score_models(models, X, *, max_cells: int = 2_000_000) -> np.ndarray:
    """``ModelBank(models).score(X)``: shape (K, N), every model's Forward
    log-likelihood of every sequence of X (N, T, d)."""
    return ModelBank(models).score(X, max_cells=max_cells)
