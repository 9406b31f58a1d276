"""Feature extraction (paper section 4.1): resample every gesture to one
length through a cubic spline, then PCA fitted on the training frames.

Glossary (shapes)
-----------------
n   samples of a raw gesture (varies, from 2 up)
T   ``n_frames``, the fixed length after resampling (Mantyjarvi et al.: 40)
d   raw features per sample (3 accelerometer axes; 1 for a UCR axis)
k   features per frame after the pipeline (``n_components_``)

Short gestures
--------------
A cubic spline needs at least 4 samples to be more than an under-determined
guess (with 2 or 3 samples scipy falls back to a line or a parabola that can
overshoot). Gestures with 2 or 3 samples are therefore resampled linearly, a
single sample is repeated, and an empty one is an error. The UCR Wii Remote
set has rows of length 2, so this path is used on real data.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from workbench.checks import NotFittedError

__all__ = ["resample", "resample_many", "FeaturePipeline", "NORMALIZATIONS"]

NORMALIZATIONS = ("none", "zscore", "mean", "rms")
# Standard deviations below this count as a constant axis (g units), so
# normalising never divides by ~0.
_STD_FLOOR = 1e-6


def _as_sequence(sequence) -> np.ndarray:
    array = np.asarray(sequence, dtype=np.float64)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2:
        raise ValueError(f"a gesture must be an array of shape (n, d), got shape {array.shape}")
    if array.shape[0] == 0:
        raise ValueError("a gesture must have at least one sample, got 0")
    if not np.all(np.isfinite(array)):
        raise ValueError("a gesture contains NaN or infinite values")
    return array


def resample(sequence, n_frames: int) -> np.ndarray:
    """Resample a gesture to ``n_frames`` frames, evenly spaced in time.

    Parameters
    ----------
    sequence : array, shape (n, d) or (n,)
        Samples at a constant rate.
    n_frames : int
        Output length T.

    Returns
    -------
    array, shape (T, d)
        Cubic spline ("not-a-knot") through the samples for n >= 4; linear
        for n = 2 or 3; the single sample repeated for n = 1.
    """
    array = _as_sequence(sequence)
    if int(n_frames) < 1:
        raise ValueError(f"n_frames must be >= 1, got {n_frames}")
    n = array.shape[0]
    if n == 1:
        return np.repeat(array, n_frames, axis=0)
    source = np.linspace(0.0, 1.0, n)
    target = np.linspace(0.0, 1.0, int(n_frames))
    if n < 4:
        return np.stack([np.interp(target, source, column) for column in array.T], axis=1)
    if n <= _CACHED_SPLINE_LENGTH:
        return _spline_matrix(n, int(n_frames)) @ array
    # imported here: scipy.interpolate costs seconds at a cold start and the app
    # needs it only when it trains or recognises
    from scipy.interpolate import CubicSpline

    return CubicSpline(source, array, axis=0)(target)


# The not-a-knot spline's values at the targets are linear in the samples:
# for one (n, T) they are a (T, n) matrix, computed once by resampling the
# identity, then every gesture of that length is one matrix product (a
# recognition resamples one short gesture; building a spline costs more).
_CACHED_SPLINE_LENGTH = 1024


@lru_cache(maxsize=256)
def _spline_matrix(n: int, n_frames: int) -> np.ndarray:
    from scipy.interpolate import CubicSpline  # late, as in resample

    source = np.linspace(0.0, 1.0, n)
    target = np.linspace(0.0, 1.0, n_frames)
    matrix = CubicSpline(source, np.eye(n), axis=0)(target)
    matrix.setflags(write=False)
    return matrix


def resample_many(sequences, n_frames: int) -> np.ndarray:
    """:func:`resample` for a list of gestures: returns (N, T, d)."""
    sequences = list(sequences)
    if not sequences:
        raise ValueError("no gestures given")
    return np.stack([resample(sequence, n_frames) for sequence in sequences])


def _normalize(sequence: np.ndarray, how: str) -> np.ndarray:
    if how == "none":
        return sequence
    mean = sequence.mean(axis=0)
    centred = sequence - mean
    if how == "mean":
        return centred
    if how == "rms":
        # Offsets kept, movement scaled to unit RMS over all axes together:
        # invariant to the size of the movement, axes keep their proportions.
        rms = np.sqrt(np.mean(centred ** 2) * centred.shape[1])
        return mean + centred / max(rms, _STD_FLOOR)
    return centred / np.maximum(sequence.std(axis=0), _STD_FLOOR)


class FeaturePipeline:
    """Per-gesture normalisation -> spline resampling -> optional velocity
    features -> standardisation -> PCA, fitted on training gestures.

    Parameters
    ----------
    n_frames : int or None
        Frames per gesture after resampling (T). None keeps each gesture's
        duration: n samples become ``ceil(n / frame_step)`` frames, so a
        slower performance has more frames (``transform`` then returns a
        list of (T_i, k) arrays when the lengths differ).
    frame_step : int
        With ``n_frames=None``: samples per frame.
    n_components : int or None
        PCA components kept (k); None keeps all of them (PCA then only
        decorrelates and orders the features, the paper's "rearranges").
    standardize : bool
        Scale every feature to unit variance over the training frames before
        PCA, so that no axis dominates the components by its units alone.
    normalize : {"none", "zscore", "mean", "rms"}
        Per-gesture normalisation of each axis before resampling: "zscore"
        removes the offset (gravity, tilt) and the amplitude, "mean" only the
        offset, "rms" only the size of the movement (the centred signal is
        scaled to unit RMS over all axes together and the offsets are added
        back). The paper uses none.
    derivatives : bool
        Append the frame-to-frame change of every feature (the velocity of
        the resampled signal), doubling d before PCA.

    Attributes
    ----------
    scale_mean_, scale_std_ : array, shape (d',)
        Standardisation of the training frames (d' = d, or 2 d with derivatives).
    pca_mean_ : array, shape (d',)
    components_ : array, shape (k, d')
        PCA axes (scikit-learn's sign convention).
    explained_variance_ratio_ : array, shape (k,)
    n_components_ : int
    """

    def __init__(self, n_frames: int | None = 40, n_components: int | None = None, *,
                 standardize: bool = False, normalize: str = "none", derivatives: bool = False,
                 frame_step: int = 2):
        self.n_frames = n_frames
        self.frame_step = frame_step
        self.n_components = n_components
        self.standardize = standardize
        self.normalize = normalize
        self.derivatives = derivatives

    def _frames(self, sequences):
        """Normalised, resampled (and differenced) gestures: (N, T, d') or, with
        ``n_frames=None`` and different lengths, a list of (T_i, d')."""
        if self.normalize not in NORMALIZATIONS:
            raise ValueError(f"normalize must be one of {NORMALIZATIONS}, got {self.normalize!r}")
        if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
            sequences = [sequences]
        normalised = [_normalize(_as_sequence(seq), self.normalize) for seq in sequences]
        if not normalised:
            raise ValueError("no gestures given")
        if self.n_frames is None:
            step = int(self.frame_step)
            if step < 1:
                raise ValueError(f"frame_step must be >= 1, got {self.frame_step}")
            frames = [resample(seq, max(int(np.ceil(seq.shape[0] / step)), 2)) for seq in normalised]
            if self.derivatives:
                frames = [np.concatenate([f, np.gradient(f, axis=0)], axis=1) for f in frames]
            if len({f.shape[0] for f in frames}) == 1:
                return np.stack(frames)
            return frames
        resampled = resample_many(normalised, self.n_frames)
        if self.derivatives:
            # Scaled by T so the velocity does not depend on the chosen length.
            velocity = np.gradient(resampled, axis=1) * (self.n_frames / 40.0) \
                if self.n_frames > 1 else np.zeros_like(resampled)
            resampled = np.concatenate([resampled, velocity], axis=2)
        return resampled

    def fit(self, sequences) -> "FeaturePipeline":
        """Fit standardisation and PCA on every frame of the training gestures.

        Parameters
        ----------
        sequences : list of arrays (n_k, d), or an array (N, n, d)
        """
        from sklearn.decomposition import PCA

        frames = self._frames(sequences)
        flat = (np.concatenate(frames) if isinstance(frames, list)
                else frames.reshape(-1, frames.shape[2]))
        if self.standardize:
            self.scale_mean_ = flat.mean(axis=0)
            self.scale_std_ = np.maximum(flat.std(axis=0), _STD_FLOOR)
        else:
            self.scale_mean_ = np.zeros(flat.shape[1])
            self.scale_std_ = np.ones(flat.shape[1])
        scaled = (flat - self.scale_mean_) / self.scale_std_
        limit = min(scaled.shape)
        wanted = limit if self.n_components is None else int(self.n_components)
        if not 1 <= wanted <= limit:
            raise ValueError(f"n_components must be between 1 and {limit} for these gestures, "
                             f"got {self.n_components}")
        if np.ptp(scaled, axis=0).max() == 0.0:
            # Every frame is the same (identical copies of a constant gesture):
            # there is no direction to find, and scikit-learn would divide 0 by 0.
            self.pca_mean_ = scaled.mean(axis=0)
            self.components_ = np.eye(scaled.shape[1])[:wanted]
            self.explained_variance_ratio_ = np.zeros(wanted)
        else:
            pca = PCA(n_components=wanted, svd_solver="full").fit(scaled)
            self.pca_mean_ = pca.mean_.copy()
            self.components_ = pca.components_.copy()
            self.explained_variance_ratio_ = pca.explained_variance_ratio_.copy()
        self.n_components_ = wanted
        self.n_input_features_ = int(flat.shape[1] // (2 if self.derivatives else 1))
        return self

    def transform(self, sequences) -> np.ndarray:
        """Features of gestures, shape (N, T, k) (a single (n, d) gesture gives (1, T, k))."""
        if not hasattr(self, "components_"):
            raise NotFittedError("FeaturePipeline is not fitted: call fit() first")
        frames = self._frames(sequences)
        expected = self.components_.shape[1]
        width = frames[0].shape[-1]
        if width != expected:
            raise ValueError(f"gestures have {width} features per frame after "
                             f"resampling, the pipeline was fitted on {expected}")
        if isinstance(frames, list):
            return [self.project(f) for f in frames]
        return self.project(frames)

    def project(self, frames: np.ndarray) -> np.ndarray:
        """Standardisation and PCA of resampled frames (..., T, d') -> (..., T, k)."""
        return ((frames - self.scale_mean_) / self.scale_std_ - self.pca_mean_) @ self.components_.T

    def resampled(self, sequence) -> np.ndarray:
        """One gesture's normalised, resampled (and differenced) frames (T, d'),
        before standardisation and PCA."""
        return self._frames([sequence])[0]

    def fit_transform(self, sequences) -> np.ndarray:
        return self.fit(sequences).transform(sequences)

    # Persistence: plain arrays and numbers, for NPZ or JSON.
    def get_state(self) -> dict:
        if not hasattr(self, "components_"):
            raise NotFittedError("FeaturePipeline is not fitted: call fit() first")
        return {"n_frames": None if self.n_frames is None else int(self.n_frames),
                "frame_step": int(self.frame_step),
                "n_components": None if self.n_components is None else int(self.n_components),
                "standardize": bool(self.standardize), "normalize": str(self.normalize),
                "derivatives": bool(self.derivatives),
                "scale_mean": self.scale_mean_, "scale_std": self.scale_std_,
                "pca_mean": self.pca_mean_, "components": self.components_,
                "explained_variance_ratio": self.explained_variance_ratio_}

    @classmethod
    def from_state(cls, state: dict) -> "FeaturePipeline":
        n_frames = state["n_frames"]
        pipeline = cls(None if n_frames is None else int(n_frames), state["n_components"],
                       standardize=bool(state["standardize"]), normalize=str(state["normalize"]),
                       derivatives=bool(state["derivatives"]),
                       frame_step=int(state.get("frame_step", 2)))
        pipeline.scale_mean_ = np.asarray(state["scale_mean"], dtype=np.float64).reshape(-1)
        pipeline.scale_std_ = np.asarray(state["scale_std"], dtype=np.float64).reshape(-1)
        pipeline.pca_mean_ = np.asarray(state["pca_mean"], dtype=np.float64).reshape(-1)
        pipeline.components_ = np.atleast_2d(np.asarray(state["components"], dtype=np.float64))
        pipeline.explained_variance_ratio_ = np.asarray(
            state["explained_variance_ratio"], dtype=np.float64).reshape(-1)
        pipeline.n_components_ = pipeline.components_.shape[0]
        d_prime = pipeline.components_.shape[1]
        for name in ("scale_mean_", "scale_std_", "pca_mean_"):
            if getattr(pipeline, name).shape != (d_prime,):
                raise ValueError(f"feature pipeline field {name[:-1]!r} has shape "
                                 f"{getattr(pipeline, name).shape}, expected ({d_prime},)")
        pipeline.n_input_features_ = d_prime // (2 if pipeline.derivatives else 1)
        return pipeline
