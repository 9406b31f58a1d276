"""The gesture recogniser (paper section 4.1): one HMM per gesture, argmax of
log P(O | lambda_i) (equation 1), with rejection of gestures outside the vocabulary.

Pipeline
--------
recording -> ``trimmed().accel`` (n, 3) -> [training only: noisy copies,
:mod:`workbench.recognition.augment`] -> :class:`FeaturePipeline` (spline
resampling to T frames, optional standardisation, PCA) -> (T, k) -> every
gesture's HMM scores it by the Forward algorithm.

Named configurations
--------------------
``"paper"``
    The paper's recipe as written: per gesture ONE ergodic HMM of 3 states with
    3-component full-covariance mixtures, trained on every sample of the gesture
    plus its noisy copies (Gaussian, SNR 4); spline resampling to 40 frames
    (Mantyjarvi et al.) and PCA keeping every component.
``"default"``
    What worked better on real Wii Remote data (the UCR set, measured with
    ``workbench evaluate``): one left-right *template* HMM per training sample (spline
    resampling to 64 frames, 32 states of about 2 frames each, one diagonal
    Gaussian per state, variance floor 0.1 in standardised units), the value
    and the frame-to-frame velocity of every axis as features, trained on the
    sample and 10 copies of its feature sequence that are slightly
    time-warped, rescaled and noisy (SNR 4); a gesture's score is the best of
    its templates. With one sample per gesture (the workbench's use) this is
    one HMM per gesture, as in the paper. The paper's single 3-state model
    averages people who perform a gesture differently into three broad states;
    a template per performance keeps them apart, and the common variance floor
    makes the templates' scores comparable.

``"size-invariant"``
    The default with every gesture's movement scaled to unit RMS (offsets
    kept) before resampling: recognition no longer depends on how big the
    gesture was (its size is what the exaggeration uses), but the UCR accuracy
    drops below DTW, since there amplitude separates the classes.

Any keyword given to :class:`GestureRecognizer` overrides the configuration.

Rejection
---------
Scores are compared per frame (log-likelihood / T). For each gesture c the
training originals give *positives* (samples of c under c's models; a sample's
own template is left out when c has others) and *negatives* (samples of the
other gestures under c's models); fresh augmented copies of c's samples,
made with seeds the training never used, join the positives as stand-ins for
new performances. The threshold is ``rejection_slack`` nats per frame below the
worst positive, or lower when the negatives come close: never above the point
``rejection`` of the way from the best negative up to the worst positive.
A gesture whose best score is below that gesture's threshold is "unknown".

Files
-----
``save(path)``: ``.json`` writes JSON, anything else NPZ (``allow_pickle=False``).
Both hold the format name, ``FORMAT_VERSION``, the settings, the feature
pipeline, every template's parameters and history, the thresholds and the
label -> limb group map. Another version or a damaged file raises ValueError
naming the file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.recognition.augment import augment
from workbench.recognition.features import FeaturePipeline
from workbench.recognition.hmm import GaussianMixtureHMM, ModelBank
from workbench.recognition.model_files import (FORMAT_NAME, FORMAT_VERSION, ModelFileError,
                                               read_model_file, write_model_file)

__all__ = ["GestureRecognizer", "Prediction", "CONFIGS", "FORMAT_NAME", "FORMAT_VERSION",
           "UNKNOWN", "gesture_array"]

UNKNOWN = "unknown"

CONFIGS: dict[str, dict] = {
    "paper": dict(n_states=3, n_mix=3, covariance_type="full", topology="ergodic", n_iter=20,
                  tol=1e-2, min_covar=1e-3, n_frames=40, n_components=None, standardize=False,
                  normalize="none", derivatives=False, n_copies=20, snr=4.0, noise="gaussian",
                  time_warp=0.0, rotation=0.0, amplitude=0.0, augment_space="raw",
                  templates="class", rejection=0.5, rejection_slack=2.0),
    "default": dict(n_states=32, n_mix=1, covariance_type="diag", topology="left-right",
                    n_iter=5, tol=1e-2, min_covar=0.1, n_frames=64, n_components=None,
                    standardize=True, normalize="none", derivatives=True, n_copies=10,
                    snr=4.0, noise="gaussian", time_warp=0.3, rotation=0.0, amplitude=0.2,
                    augment_space="features", templates="sample", rejection=0.5,
                    rejection_slack=2.0),
}
# The default with the movement's size normalised away (features "rms"): a
# gesture performed at half or twice the size scores like the original, at
# the cost of the amplitude cues that tell people's gestures apart on the UCR
# set (``workbench evaluate`` measures both).
CONFIGS["size-invariant"] = dict(CONFIGS["default"], normalize="rms")
TEMPLATE_MODES = ("class", "sample")


def gesture_array(item) -> np.ndarray:
    """The samples of one gesture as (n, d): a Recording's press window
    (``trimmed().accel``) or an array (a 1-D array is one axis)."""
    if hasattr(item, "trimmed") and hasattr(item, "accel"):
        return np.asarray(item.trimmed().accel, dtype=np.float64)
    array = np.asarray(item, dtype=np.float64)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2:
        raise ValueError(f"a gesture must be a Recording or an (n, d) array, got shape {array.shape}")
    return array


def is_motionless(gesture: np.ndarray) -> bool:
    """Whether a gesture (n, d) does not move at all: every axis constant to
    within 1e-6 of its size (the remote's resolution is about 1e-2 g)."""
    if gesture.shape[0] < 2:
        return True
    spread = np.ptp(gesture, axis=0)
    return bool(np.all(spread <= 1e-6 * (1.0 + np.abs(gesture).max(axis=0))))


@dataclass(frozen=True)
class Prediction:
    """The recogniser's answer for one gesture.

    label : the recognised gesture, or ``"unknown"`` when rejected.
    log_likelihoods : label -> log P(O | lambda) (the best template's), every gesture.
    accepted : whether the best score passed that gesture's threshold.
    best_label : the gesture with the highest log-likelihood, even when rejected.
    per_frame : the best log-likelihood / T; threshold : the best gesture's threshold (per frame).
    """

    label: str
    log_likelihoods: dict
    accepted: bool
    best_label: str
    per_frame: float = float("nan")
    threshold: float = float("nan")
    ranking: list = field(default_factory=list)


class GestureRecognizer:
    """One HMM per gesture (or per training sample), scored by the Forward algorithm.

    Parameters
    ----------
    config : {"paper", "default", "size-invariant"}
        The named configuration whose settings fill every keyword left as None.
    n_states, n_mix, covariance_type, topology, n_iter, tol, min_covar
        The HMMs (see :class:`GaussianMixtureHMM`).
    n_frames, n_components, standardize, normalize, derivatives
        The feature pipeline (see :class:`FeaturePipeline`); ``n_components``
        larger than the features available is clipped to them.
    n_copies, snr, noise, time_warp, rotation, amplitude
        Augmentation of every training sample (see :func:`augment`).
    augment_space : {"raw", "features"}
        Make the copies from the raw samples (the paper: noise on the
        accelerations) or from the sample's feature sequence (T, k), so that
        the SNR holds for every feature the HMM sees.
    templates : {"class", "sample"}
        One HMM per gesture from all its samples, or one per training sample.
    rejection, rejection_slack : float
        Where the rejection thresholds sit (module docstring).
    random_state : int
        Seeds the copies and the HMMs.

    Attributes
    ----------
    labels_ : list of str
    pipeline : FeaturePipeline
    models : dict label -> GaussianMixtureHMM (the gesture's first template)
    templates_ : dict label -> list of GaussianMixtureHMM
    training_history : dict label -> list of float (the first template's EM log-likelihoods)
    thresholds_ : dict label -> float, per frame
    groups : dict label -> limb group name (from a Vocabulary's ``groups`` when given)
    settings : dict, the resolved configuration
    """

    def __init__(self, n_states=None, n_mix=None, covariance_type=None, n_frames=None,
                 n_components=None, n_copies=None, snr=None, noise=None, config: str = "default",
                 random_state: int = 0, **overrides):
        if config not in CONFIGS:
            raise ValueError(f"config must be one of {sorted(CONFIGS)}, got {config!r}")
        unknown = set(overrides) - set(CONFIGS[config])
        if unknown:
            raise TypeError(f"unknown GestureRecognizer settings: {sorted(unknown)}")
        settings = dict(CONFIGS[config])
        given = dict(n_states=n_states, n_mix=n_mix, covariance_type=covariance_type,
                     n_frames=n_frames, n_components=n_components, n_copies=n_copies, snr=snr,
                     noise=noise, **overrides)
        settings.update({key: value for key, value in given.items() if value is not None})
        if settings["augment_space"] not in ("raw", "features"):
            raise ValueError(f"augment_space must be 'raw' or 'features', got {settings['augment_space']!r}")
        if settings["augment_space"] == "features" and settings["rotation"]:
            raise ValueError("rotation turns the remote's axes: it needs augment_space='raw'")
        if settings["templates"] not in TEMPLATE_MODES:
            raise ValueError(f"templates must be one of {TEMPLATE_MODES}, got {settings['templates']!r}")
        self.config = config
        self.random_state = int(random_state)
        self.settings = settings
        self.groups: dict[str, str] = {}

    def __getattr__(self, name):
        settings = self.__dict__.get("settings")
        if settings is not None and name in settings:
            return settings[name]
        raise AttributeError(f"'GestureRecognizer' object has no attribute {name!r}")

    def __repr__(self):
        return f"GestureRecognizer(config={self.config!r}, labels={getattr(self, 'labels_', None)})"

    # -------------------------------------------------------------- training
    def _hmm(self, seed: int) -> GaussianMixtureHMM:
        s = self.settings
        return GaussianMixtureHMM(int(s["n_states"]), int(s["n_mix"]), s["covariance_type"],
                                  n_iter=int(s["n_iter"]), tol=float(s["tol"]),
                                  topology=s["topology"], min_covar=float(s["min_covar"]),
                                  random_state=seed)

    def _copies(self, gesture: np.ndarray, seed: int) -> np.ndarray:
        """Feature sequences (C, T, k) of the augmented copies of one gesture (n, d)."""
        s = self.settings
        if int(s["n_copies"]) <= 0:
            return np.empty((0, int(s["n_frames"]), self.pipeline.n_components_))
        in_features = s["augment_space"] == "features"
        source = self.pipeline.transform([gesture])[0] if in_features else gesture
        kind = s["noise"] if source.var(axis=0).max() > 0 else "none"
        copies = augment(source, int(s["n_copies"]), float(s["snr"]), kind=kind, seed=seed,
                         time_warp_strength=float(s["time_warp"]),
                         rotation_deg=float(s["rotation"]) if gesture.shape[1] > 1 else 0.0,
                         amplitude=float(s["amplitude"]))
        return copies if in_features else self.pipeline.transform(list(copies))

    def fit(self, vocabulary: dict, on_iteration: Callable[[str, int, float], None] | None = None):
        """Train from ``{label: [Recording or (n, d) array, ...]}``.

        Parameters
        ----------
        vocabulary : dict
            At least one gesture with at least one sample; every sample has the
            same number of axes. A :class:`workbench.capture.io.Vocabulary` also
            gives its limb groups.
        on_iteration : callable(label, iteration, log_likelihood), optional
            Called after every Baum-Welch iteration of every gesture (of its
            first template).

        Returns
        -------
        self
        """
        if not isinstance(vocabulary, dict) or not vocabulary:
            raise ValueError("the vocabulary is empty: give {label: [recordings...]}")
        by_label = {str(label): items for label, items in vocabulary.items()}
        if len(by_label) != len(vocabulary):
            raise ValueError("two gestures have the same name once written as text")
        labels = sorted(by_label)
        if UNKNOWN in labels:
            raise ValueError(f"{UNKNOWN!r} is reserved for rejected gestures; rename that gesture")
        samples: dict[str, list[np.ndarray]] = {}
        for label in labels:
            items = by_label[label]
            if isinstance(items, np.ndarray) and items.ndim in (2, 3):
                items = list(items) if items.ndim == 3 else [items]
            arrays = [gesture_array(item) for item in items]
            if not arrays:
                raise ValueError(f"gesture {label!r} has no samples")
            for index, array in enumerate(arrays):
                if array.shape[0] == 0:
                    raise ValueError(f"gesture {label!r}, sample {index}: it is empty "
                                     "(no samples in the press window)")
            samples[label] = arrays
        widths = {array.shape[1] for arrays in samples.values() for array in arrays}
        if len(widths) != 1:
            raise ValueError(f"samples have different numbers of axes: {sorted(widths)}")
        s = self.settings
        originals = [array for label in labels for array in samples[label]]
        width = next(iter(widths)) * (2 if s["derivatives"] else 1)
        n_components = None if s["n_components"] is None else min(int(s["n_components"]), width)
        self.pipeline = FeaturePipeline(int(s["n_frames"]), n_components,
                                        standardize=bool(s["standardize"]),
                                        normalize=s["normalize"],
                                        derivatives=bool(s["derivatives"])).fit(originals)
        self.labels_ = labels
        self._bank = None
        self.templates_ = {}
        self.template_sources_ = {}
        self.template_histories_ = {}
        for class_index, label in enumerate(labels):
            arrays = samples[label]
            groups = ([list(range(len(arrays)))] if s["templates"] == "class"
                      else [[i] for i in range(len(arrays))])
            models, histories = [], []
            for template_index, members in enumerate(groups):
                seed = self.random_state + 1000 * class_index + template_index
                features = np.concatenate(
                    [self.pipeline.transform([arrays[m] for m in members])]
                    + [self._copies(arrays[m], seed * 7919 + m) for m in members])
                callback = None
                if on_iteration is not None and template_index == 0:
                    callback = (lambda label: lambda i, ll: on_iteration(label, i, ll))(label)
                model = self._hmm(seed).fit(features, on_iteration=callback)
                models.append(model)
                histories.append(list(model.history_))
            self.templates_[label] = models
            self.template_sources_[label] = groups
            self.template_histories_[label] = histories
        groups = getattr(vocabulary, "groups", None)
        if isinstance(groups, dict):
            self.groups = {str(k): str(v) for k, v in groups.items() if v and str(k) in labels}
        self._calibrate(samples)
        return self

    @property
    def models(self) -> dict:
        """label -> GaussianMixtureHMM: the gesture's first (with one sample: only) template."""
        self._check_fitted()
        return {label: models[0] for label, models in self.templates_.items()}

    @property
    def training_history(self) -> dict:
        """label -> EM log-likelihood per iteration (the first template's)."""
        self._check_fitted()
        return {label: list(histories[0]) for label, histories in self.template_histories_.items()}

    def _check_fitted(self):
        if not hasattr(self, "templates_"):
            raise ValueError("GestureRecognizer is not fitted: call fit() or load() first")

    # --------------------------------------------------------------- scoring
    def _template_scores(self, features: np.ndarray) -> dict[str, np.ndarray]:
        """label -> (n_templates, N) log-likelihoods of features (N, T, k)."""
        bank = self.__dict__.get("_bank")
        if bank is None:
            bank = ModelBank([model for label in self.labels_ for model in self.templates_[label]])
            self._bank = bank
        scores = bank.score(features)
        out, start = {}, 0
        for label in self.labels_:
            count = len(self.templates_[label])
            out[label] = scores[start:start + count]
            start += count
        return out

    def features(self, gestures) -> np.ndarray:
        """The pipeline's features of gestures (Recordings or arrays): (N, T, k)."""
        self._check_fitted()
        return self.pipeline.transform([gesture_array(g) for g in gestures])

    def score_many(self, gestures) -> np.ndarray:
        """log P(O | lambda) of each gesture under each label (best template):
        shape (N, n_labels), columns in the order of ``labels_``."""
        per_template = self._template_scores(self.features(gestures))
        return np.stack([per_template[label].max(axis=0) for label in self.labels_], axis=1)

    def _calibrate(self, samples: dict[str, list[np.ndarray]]):
        s = self.settings
        T = float(s["n_frames"])
        owners = [(label, index) for label in self.labels_ for index in range(len(samples[label]))]
        features = self.pipeline.transform([samples[label][i] for label, i in owners])
        per_template = self._template_scores(features)
        self.thresholds_ = {}
        for class_index, label in enumerate(self.labels_):
            scores = per_template[label] / T                   # (n_templates, N)
            sources = self.template_sources_[label]
            positives, negatives = [], []
            for column, (owner, index) in enumerate(owners):
                if owner != label:
                    negatives.append(scores[:, column].max())
                    continue
                others = [t for t, members in enumerate(sources) if index not in members]
                use = others if others else range(len(sources))
                positives.append(max(scores[t, column] for t in use))
            # Fresh augmented copies (seeds never used in training) stand in for
            # new performances: they are further from the model than the originals.
            fresh = np.concatenate([self._copies(array, 10_000_019 + 1000 * class_index + index)
                                    for index, array in enumerate(samples[label])])
            if fresh.shape[0]:
                own = ModelBank(self.templates_[label]).score(fresh)
                positives.extend(own.max(axis=0) / T)
            worst_positive = float(min(positives))
            threshold = worst_positive - float(s["rejection_slack"])
            if negatives:
                best_negative = float(max(negatives))
                between = best_negative + float(s["rejection"]) * (worst_positive - best_negative)
                threshold = min(threshold, between)
            self.thresholds_[label] = threshold

    def predict_many(self, gestures) -> list[Prediction]:
        """:meth:`predict` for several gestures at once (one batch per template).
        A gesture without any movement is never accepted."""
        gestures = [gesture_array(g) for g in gestures]
        scores = self.score_many(gestures)
        T = float(self.settings["n_frames"])
        predictions = []
        for row, gesture in zip(scores, gestures):
            order = np.argsort(-row, kind="stable")
            best = self.labels_[int(order[0])]
            per_frame = float(row[order[0]] / T)
            threshold = float(self.thresholds_[best])
            accepted = bool(np.isfinite(per_frame) and per_frame >= threshold
                            and not is_motionless(gesture))
            predictions.append(Prediction(
                label=best if accepted else UNKNOWN,
                log_likelihoods={label: float(value) for label, value in zip(self.labels_, row)},
                accepted=accepted, best_label=best, per_frame=per_frame, threshold=threshold,
                ranking=[self.labels_[int(i)] for i in order]))
        return predictions

    def predict(self, recording) -> Prediction:
        """Recognise one gesture (a Recording, its press window is used, or an (n, d) array)."""
        return self.predict_many([recording])[0]

    # ----------------------------------------------------------- persistence
    def _state(self) -> dict:
        self._check_fitted()
        pipeline = self.pipeline.get_state()
        return {
            "format": FORMAT_NAME, "version": FORMAT_VERSION, "config": self.config,
            "random_state": self.random_state, "settings": self.settings,
            "labels": list(self.labels_), "groups": dict(self.groups),
            "thresholds": {k: float(v) for k, v in self.thresholds_.items()},
            "pipeline": pipeline,
            "templates": {label: [{"members": members, "history": history,
                                   "parameters": model.get_parameters(),
                                   "topology": model.topology, "min_covar": model.min_covar}
                                  for model, members, history in zip(
                                      self.templates_[label], self.template_sources_[label],
                                      self.template_histories_[label])]
                          for label in self.labels_},
        }

    def save(self, path) -> Path:
        """Write the trained recogniser, atomically: ``.json`` -> JSON, otherwise NPZ
        (see :mod:`workbench.recognition.model_files`)."""
        return write_model_file(path, self._state())

    @classmethod
    def load(cls, path) -> "GestureRecognizer":
        """Read a file written by :meth:`save` (JSON or NPZ); every field is
        checked, and a bad file raises ValueError naming the file and field."""
        path = Path(path)
        return cls._from_state(read_model_file(path), path)

    @classmethod
    def _from_state(cls, state, path) -> "GestureRecognizer":
        """A recogniser from a state that :func:`read_model_file` validated."""
        try:
            settings = state["settings"]
            if state["config"] not in CONFIGS:
                raise ValueError(f"config: unknown configuration {state['config'][:40]!r}")
            missing = sorted(set(CONFIGS[state["config"]]) - set(settings))
            if missing:
                raise ValueError(f"settings: missing field {missing[0]!r}")
            if settings["n_frames"] != state["pipeline"]["n_frames"]:
                raise ValueError("settings.n_frames: differs from pipeline.n_frames")
            recognizer = cls(config=state["config"], random_state=int(state["random_state"]),
                             **{k: v for k, v in settings.items() if k in CONFIGS[state["config"]]})
            recognizer.settings = dict(settings)
            recognizer.labels_ = list(state["labels"])
            recognizer.groups = dict(state["groups"])
            recognizer.thresholds_ = {k: float(v) for k, v in state["thresholds"].items()}
            recognizer.pipeline = FeaturePipeline.from_state(state["pipeline"])
            recognizer.templates_, recognizer.template_sources_ = {}, {}
            recognizer.template_histories_ = {}
            for label in recognizer.labels_:
                entries = state["templates"][label]
                recognizer.templates_[label] = [
                    GaussianMixtureHMM.from_parameters(
                        **entry["parameters"], n_iter=int(settings.get("n_iter") or 1),
                        topology=entry["topology"], min_covar=float(entry["min_covar"]))
                    for entry in entries]
                recognizer.template_sources_[label] = [list(e["members"]) for e in entries]
                recognizer.template_histories_[label] = [list(e["history"]) for e in entries]
        except (KeyError, TypeError, ValueError) as error:
            message = str(error).splitlines()[0][:200] if str(error) else type(error).__name__
            raise ModelFileError(f"{path}: {message}") from None
        return recognizer
