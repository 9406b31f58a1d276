"""Left-right templates laid end to end: the Forward pass of one recognition.

The default recipe scores a gesture against one left-right template per
training sample, each a chain whose steps stay, advance or skip a few states
(its transition matrix is banded above the diagonal), with one diagonal
Gaussian per state. :class:`~workbench.recognition.model_bank.ModelBank`
stacks such models as dense (K, S, S) matrices padded to one size, so a step
costs K small matrix products. Here the K chains are laid end to end in one
vector of all their states (no padding), and a Forward step is a handful of
shifted multiply-adds along it: ``alpha'[i] = sum_j A[i - j, i] alpha[i - j]``
for j = 0 .. the widest jump, with the coefficients zero wherever i - j lies
in another template. Each template keeps its own scale per step (Rabiner's
scaling, the sums taken per template with ``np.add.reduceat``), so every
score equals the dense model's; a scale that underflows (all of a
template's mass on states that explain a frame extremely badly) makes
:meth:`ChainBank.score` answer None and the caller falls back to the dense
path, which has a log-space fallback.

The same states also make the *threshold model* of Lee and Kim (1999, "An
HMM-based threshold model approach for gesture recognition"): one ergodic
HMM over every state of every template, each state keeping its own
self-transition and leaving to any other state with equal probability,
entered in any state. It can string together pieces of all the known
gestures in any order, but pays for every jump (about log of the number of
states), so it explains a performance of a known gesture less well than that
gesture's template, and a performance of anything else (a new movement, or
known pieces in a new order) better than the closest template:
:meth:`ChainBank.score_with_threshold` gives both scores in one pass.

Shapes: K templates, S_k states each, S = sum S_k, d features; a sequence
(T, d), or N of one length (N, T, d).
"""

from __future__ import annotations

import numpy as np

from workbench.recognition.forward import log_forward, logsumexp

__all__ = ["ChainBank", "chainable", "threshold_stays", "threshold_transitions"]

_MIN_SCALE = 1e-280
# Rescale alpha every few frames only (each rescaling costs more than a step).
_RESCALE_EVERY = 4
# Up to this many states in all, a step is one product with the dense
# block-diagonal transition matrix; beyond, shifted multiply-adds along the band.
_DENSE_STATES = 512
LOG_2PI = np.log(2.0 * np.pi)


def _band_width(transmat: np.ndarray) -> int | None:
    """The widest forward jump of a left-right transition matrix, or None when
    it has a backward transition."""
    if np.any(np.tril(transmat, -1)):
        return None
    rows, cols = np.nonzero(transmat)
    return int((cols - rows).max()) if rows.size else 0


def chainable(models) -> bool:
    """Whether the models are left-right, one diagonal Gaussian per state."""
    return bool(models) and all(
        model.covariance_type == "diag" and model.n_mix == 1
        and _band_width(model.transmat_) is not None for model in models)


def threshold_stays(models) -> np.ndarray:
    """The threshold model's self-transitions (S,): see :func:`threshold_transitions`."""
    stays = []
    for model in models:
        stay = np.diag(model.transmat_).astype(np.float64)
        if stay.size > 1:
            stay = np.minimum(stay, float(np.median(stay[:-1])))
        stays.append(stay)
    return np.clip(np.concatenate(stays), 0.0, 1.0 - 1e-6)


def threshold_transitions(models) -> np.ndarray:
    """The threshold model's transition matrix (S, S) over the states of the
    models laid end to end: each state keeps its own self-transition, at most
    the median of its template's (a template's last state keeps all its mass,
    the chain ends there: it gets the median), and the rest is shared equally
    by every other state."""
    stay = threshold_stays(models)
    S = stay.size
    if S == 1:
        return np.ones((1, 1))
    matrix = np.repeat(((1.0 - stay) / (S - 1))[:, None], S, axis=1)
    matrix[np.arange(S), np.arange(S)] = stay
    return matrix


class ChainBank:
    """Fitted left-right diagonal one-Gaussian HMMs scored as one chain.

    Parameters
    ----------
    models : sequence of GaussianMixtureHMM, see :func:`chainable`. They must
        not change afterwards.
    """

    def __init__(self, models):
        if not chainable(models):
            raise ValueError("a chain bank needs left-right models with one diagonal Gaussian "
                             "per state")
        sizes = np.array([model.n_states for model in models])
        self.n_models = len(models)
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        self.ends = np.cumsum(sizes)
        self.sizes = sizes
        self.width = max(_band_width(model.transmat_) for model in models)
        total = int(sizes.sum())
        means = np.concatenate([model.means_[:, 0, :] for model in models])      # (S, d)
        covars = np.concatenate([model.covars_[:, 0, :] for model in models])    # (S, d)
        precision = 1.0 / covars
        d = means.shape[1]
        # log N(o | mu, diag v) = c - 0.5 o^2 . p + o . (mu p), with c below
        self.precision_t = np.ascontiguousarray(-0.5 * precision.T)               # (d, S)
        self.linear_t = np.ascontiguousarray((means * precision).T)               # (d, S)
        self.constants = (-0.5 * (d * LOG_2PI + np.log(covars).sum(axis=1)
                                  + (means * means * precision).sum(axis=1)))
        self.startprob = np.concatenate([model.startprob_ for model in models])
        # band[j][i] = A[i - j, i] inside a template, 0 across its start
        self.band = np.zeros((self.width + 1, total))
        for start, model in zip(self.starts, models):
            A = model.transmat_
            for j in range(self.width + 1):
                diagonal = np.diagonal(A, offset=j)                               # A[i, i + j]
                self.band[j, start + j:start + model.n_states] = diagonal
        self.n_features = d
        self._models = list(models)
        self._threshold = self._stay = None
        self._dense = None
        if total <= _DENSE_STATES:
            self._dense = np.zeros((total, total))
            for start, model in zip(self.starts, models):
                S = model.n_states
                self._dense[start:start + S, start:start + S] = model.transmat_

    def _part(self, first: int, last: int):
        """The arrays of templates first .. last - 1 (views)."""
        a, b = int(self.starts[first]), int(self.ends[last - 1])
        return a, b, self.starts[first:last] - a, self.sizes[first:last]

    def _log_b(self, X, a: int, b: int) -> np.ndarray:
        """Frame log-densities (N, T, b - a) of states a .. b - 1."""
        N, T, d = X.shape
        frames = X.reshape(N * T, d)
        return ((frames * frames) @ self.precision_t[:, a:b] + frames @ self.linear_t[:, a:b]
                + self.constants[a:b]).reshape(N, T, b - a)

    def score(self, X, *, end_in_last_state: bool = False, templates=None) -> np.ndarray | None:
        """log P(O | lambda_k), shape (K, N) (or (k,) templates given as a
        range ``(first, last)``), of one sequence (T, d) or of N (N, T, d);
        None when a per-template scale underflows (use the dense path)."""
        X = np.asarray(X, dtype=np.float64)
        single = X.ndim == 2
        if single:
            X = X[None]
        if X.shape[-1] != self.n_features:
            raise ValueError(f"sequences have {X.shape[-1]} features, the models {self.n_features}")
        first, last = (0, self.n_models) if templates is None else templates
        a, b, starts, sizes = self._part(first, last)
        step = self._dense[a:b, a:b] if self._dense is not None else None
        result = _scaled_blocks(self._log_b(X, a, b), starts, sizes, self.startprob[a:b],
                                step, self.band[:, a:b])
        if result is None:
            return None
        scores, alpha = result                                                    # (N, k)
        if end_in_last_state:
            with np.errstate(divide="ignore"):
                scores = scores + np.log(alpha[:, starts + sizes - 1])
        scores = scores.T                                                         # (k, N)
        return scores[:, 0] if single else scores

    def threshold_matrix(self) -> np.ndarray:
        """The threshold model's transitions (S, S), made once."""
        if getattr(self, "_threshold", None) is None:
            self._threshold = threshold_transitions(self._models)
        return self._threshold

    def score_with_threshold(self, x, template: int, *, end_in_last_state: bool = False):
        """(log P(x | template), log P(x | threshold model)) of one sequence
        x (T, d), in one scaled Forward pass over the template's states and
        the threshold model's (all states, block-diagonal); in log space when
        a scale underflows."""
        x = np.asarray(x, dtype=np.float64)[None]
        a, b, _, _ = self._part(template, template + 1)
        total = int(self.ends[-1])
        log_all = self._log_b(x, 0, total)                                        # (1, T, S)
        size = b - a
        if total > _DENSE_STATES:
            own = self.score(x[0], end_in_last_state=end_in_last_state,
                             templates=(template, template + 1))
            if own is None:
                chain = log_forward(self.startprob[a:b], self._models[template].transmat_,
                                    log_all[..., a:b])[0, -1]
                own = [chain[-1] if end_in_last_state else logsumexp(chain, axis=-1)]
            return float(own[0]), self._threshold_score(log_all[0])
        log_b = np.concatenate([log_all[..., a:b], log_all], axis=-1)
        steps = self.__dict__.setdefault("_threshold_steps", {})
        if template not in steps:
            step = np.zeros((size + total, size + total))
            step[:size, :size] = self._models[template].transmat_
            step[size:, size:] = self.threshold_matrix()
            steps[template] = step, np.concatenate([self.startprob[a:b],
                                                    np.full(total, 1.0 / total)])
        step, start = steps[template]
        starts, sizes = np.array([0, size]), np.array([size, total])
        result = _scaled_blocks(log_b, starts, sizes, start, step, None)
        if result is None:
            # a scale underflowed: the same recursions in log space
            chain = log_forward(start[:size], step[:size, :size], log_b[..., :size])[0, -1]
            whole = log_forward(start[size:], step[size:, size:], log_b[..., size:])[0, -1]
            own = chain[-1] if end_in_last_state else logsumexp(chain, axis=-1)
            return float(own), float(logsumexp(whole, axis=-1))
        scores, alpha = result
        own = scores[0, 0]
        if end_in_last_state:
            with np.errstate(divide="ignore"):
                own = own + np.log(alpha[0, size - 1])
        return float(own), float(scores[0, 1])


    def _threshold_score(self, log_b: np.ndarray) -> float:
        """log P of frames (T, S) under the threshold model, for many states:
        a step is ``alpha * stay + (sum(alpha * leave) - alpha * leave) / (S - 1)``
        (no S x S matrix), scaled every frame, in log space on underflow."""
        matrix_free = getattr(self, "_stay", None)
        if matrix_free is None:
            diagonal = threshold_stays(self._models) if len(self.startprob) > 1 else np.ones(1)
            matrix_free = self._stay = (diagonal, 1.0 - diagonal)
        stay, leave = matrix_free
        S = stay.size
        shift = log_b.max(axis=1)
        with np.errstate(under="ignore"):
            B = np.exp(log_b - shift[:, None])
        alpha = B[0] / S
        total = 0.0
        for t in range(log_b.shape[0]):
            if t:
                out = alpha * leave
                alpha = alpha * stay + (out.sum() - out) / max(S - 1, 1)
                alpha *= B[t]
            scale = float(alpha.sum())
            if not scale >= _MIN_SCALE:
                whole = log_forward(np.full(S, 1.0 / S), self.threshold_matrix(), log_b[None])
                return float(logsumexp(whole[0, -1], axis=-1))
            total += np.log(scale)
            alpha /= scale
        return float(total + shift.sum())


def _scaled_blocks(log_b, starts, sizes, startprob, step, band):
    """Scaled Forward over chains laid end to end, each block of states
    (``starts``, ``sizes``) scaled on its own. log_b (N, T, S); a step is
    ``alpha @ step`` (dense (S, S)) or, with ``step`` None, the shifted
    multiply-adds of ``band`` (width + 1, S). Returns (log P summed over each
    block's states (N, k), the last scaled alpha (N, S)) or None on underflow."""
    N, T, _ = log_b.shape
    shift = np.maximum.reduceat(log_b, starts, axis=-1)                          # (N, T, k)
    if not np.isfinite(shift).all():
        return None
    rescales = list(range(0, T, _RESCALE_EVERY))
    if rescales[-1] != T - 1:
        rescales.append(T - 1)
    sums = np.empty((len(rescales), N, len(sizes)))
    width = 0 if band is None else band.shape[0] - 1
    # (the method forms: on arrays this small the numpy functions' wrappers
    # cost as much as the work)
    with np.errstate(under="ignore", divide="ignore", invalid="ignore", over="ignore"):
        B = np.exp(log_b - shift.repeat(sizes, axis=-1))
        B = np.ascontiguousarray(B.transpose(1, 0, 2))                           # (T, N, S)
        alpha = startprob * B[0]
        spare = np.empty_like(alpha)
        # B <= 1 and the steps only move mass, so between rescalings the sums
        # fall by at most the product of a few frames' factors.
        np.add.reduceat(alpha, starts, axis=-1, out=sums[0])                    # (N, k)
        alpha /= sums[0].repeat(sizes, axis=-1)
        taken = 1
        for t in range(1, T):
            if step is not None:
                np.matmul(alpha, step, out=spare)
            else:
                np.multiply(alpha, band[0], out=spare)
                for j in range(1, width + 1):
                    spare[:, j:] += band[j, j:] * alpha[:, :-j]
            alpha, spare = spare, alpha
            alpha *= B[t]
            if t == rescales[taken]:
                np.add.reduceat(alpha, starts, axis=-1, out=sums[taken])
                alpha /= sums[taken].repeat(sizes, axis=-1)
                taken += 1
        smallest = sums.min()
        log_scale = np.log(sums).sum(axis=0)
    if not (smallest >= _MIN_SCALE and np.isfinite(smallest)):
        return None
    return log_scale + shift.sum(axis=1), alpha
