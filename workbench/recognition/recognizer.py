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
Scores are compared per frame (log-likelihood / T). ``threshold_rule="threshold-model"``
(the default recipe): the best gesture's best template scores the performance
again after :func:`match_pose` has held it like that template's sample (the
shortest rotation between their mean readings, which are gravity in the
remote's frame) and made it the sample's size (RMS of the movement about the
mean); the *threshold model* of Lee and Kim (1999) scores the same matched
performance: one ergodic HMM over every state of every template, each state
keeping its self-transition and leaving to any other state with equal
probability (:mod:`workbench.recognition.chain_bank`). The check is the
difference of the two per frame, and the gesture is accepted when it is at
least ``-rejection_slack`` (0: the template must explain the performance
better than the threshold model). Why this rule: the template and the
threshold model see the same performance, so what makes a later performance
score low under its template (a faster or slower tempo, which changes the
shape of a swing's accelerations; a sloppy stroke) lowers the threshold
model's score too, while a performance of something else -- a new movement,
or known strokes in a new order -- is explained better by the threshold
model, which may string together pieces of every known gesture. No slack has
to be fitted to one protocol: 0 is the rule as defined, and on the
per-person protocols measured it is about the largest offset that still
rejects at least 90 % of the left-out gestures for every person (0.1 does
not: the README's numbers). The plain scores still pick the label: size and
tilt tell gestures apart (a bigger push is still a push, but on the UCR
recordings amplitude separates the classes), while the check asks only
whether the movement's shape is the gesture's. The rule needs left-right
templates of one diagonal Gaussian per state (the default recipe's).
``threshold_rule="normalized"`` (the previous default): the same pose-matched
score, accepted when it is at most ``rejection_slack`` nats per frame below
the worst score of the gesture's own samples under its templates (1.2 nats).
``threshold_rule="own"``: the same threshold on the plain
score (the default before that, 2.0 nats). ``threshold_rule="calibrated"`` (the
``paper`` and ``resampled`` recipes): for each gesture c the
training originals give *positives* (samples of c under c's models; a sample's
own template is left out when c has others) and *negatives* (samples of the
other gestures under c's models); fresh augmented copies of c's samples,
made with seeds the training never used (``10_000_019 + 1000 c`` + the
sample's index), join the positives as stand-ins for new performances. The
threshold is ``rejection_slack`` nats per frame below the worst positive, or
lower when the negatives come close: never above the point ``rejection`` of the way from the best negative up to the worst positive.
A gesture whose check is below that gesture's threshold is "unknown"
(:class:`Prediction` gives the check and the line the plain score must reach).

Files
-----
``save(path)``: ``.json`` writes JSON, anything else NPZ (``allow_pickle=False``).
Both hold the format name, ``FORMAT_VERSION`` (versions 2 and 3, from before
the "threshold-model" rule, are read too: their rule is in their settings), the settings, the feature
pipeline, every template's parameters and history, the thresholds and the
label -> limb group map. Another version or a damaged file raises ValueError
naming the file.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.checks import NotFittedError
from workbench.recognition.augment import augment
from workbench.recognition.chain_bank import ChainBank, chainable
from workbench.recognition.features import FeaturePipeline
from workbench.motion.rotations import shortest_arc_matrices
from workbench.recognition.hmm import GaussianMixtureHMM, ModelBank
from workbench.recognition.model_files import (FORMAT_NAME, FORMAT_VERSION, ModelFileError,
                                               read_model_file, write_model_file)

__all__ = ["GestureRecognizer", "Prediction", "RECIPES", "CONFIGS", "FORMAT_NAME",
           "FORMAT_VERSION", "UNKNOWN", "gesture_array", "match_pose", "skip_transitions",
           "trim_still_ends"]

UNKNOWN = "unknown"

# Every parameter of GestureRecognizer with the default recipe's value.
_DEFAULTS = dict(n_states=32, n_mix=1, covariance_type="diag", topology="left-right",
                 max_skip=2, end_state=True, n_iter=5, tol=1e-2, min_covar=0.1,
                 variance_floor="fixed", n_frames=None, frame_step=2, states_per_frame=0.5,
                 n_components=None, standardize=False, normalize="none", derivatives=False,
                 trim=True, n_copies=10, snr=4.0, noise="gaussian", time_warp=0.3, rotation=10.0,
                 amplitude=0.2, augment_space="raw", templates="sample", max_templates=10,
                 threshold_rule="threshold-model", rejection=0.5, rejection_slack=0.0,
                 random_state=0)
RECIPES: dict[str, dict] = {
    "paper": dict(_DEFAULTS, n_states=3, n_mix=3, covariance_type="full", topology="ergodic",
                  max_skip=0, end_state=False, n_iter=20, min_covar=1e-3, n_frames=40,
                  states_per_frame=None, trim=False, n_copies=20, time_warp=0.0, rotation=0.0,
                  amplitude=0.0, augment_space="raw", templates="class",
                  threshold_rule="calibrated", rejection_slack=2.0),
    "default": dict(_DEFAULTS),
    # The previous default: every gesture resampled to 64 frames, 32 states,
    # value and velocity standardised, any end state.
    "resampled": dict(_DEFAULTS, max_skip=0, end_state=False, n_frames=64,
                      states_per_frame=None, standardize=True, derivatives=True, trim=False,
                      rotation=0.0, augment_space="features", threshold_rule="calibrated",
                      rejection_slack=2.0),
}
# The default with the movement's size normalised away (features "rms"): a
# gesture performed at half or twice the size scores like the original, at
# the cost of the amplitude cues that tell people's gestures apart on the UCR set.
# (No cut of the still ends: where the movement starts depends on its size.)
RECIPES["size-invariant"] = dict(RECIPES["default"], normalize="rms", trim=False)
CONFIGS = RECIPES  # the name the app's settings menu uses
TEMPLATE_MODES = ("class", "sample")
VARIANCE_FLOORS = ("fixed", "noise")
THRESHOLD_RULES = ("threshold-model", "normalized", "own", "calibrated")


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
    spread = gesture.max(axis=0) - gesture.min(axis=0)
    return bool((spread <= 1e-6 * (1.0 + np.abs(gesture).max(axis=0))).all())


@dataclass(frozen=True)
class Prediction:
    """The recogniser's answer for one gesture.

    label : the recognised gesture, or ``"unknown"`` when rejected.
    log_likelihoods : label -> log P(O | lambda) (the best template's), every gesture.
    accepted : whether the best score passed that gesture's threshold.
    best_label : the gesture with the highest log-likelihood, even when rejected.
    per_frame : the best log-likelihood / T.
    ranking : every label, the best score first (equal scores in the order of
        ``labels_``, so that a tie always gives the same label).
    check : the score the rejection compares with the best gesture's threshold
        (per frame): ``per_frame`` itself; with ``threshold_rule="normalized"``
        the gesture's per-frame score after :func:`match_pose`; with
        "threshold-model" that score minus the threshold model's on the same
        matched gesture (the threshold is then ``-rejection_slack``).
    threshold : the line ``per_frame`` must reach to be accepted: the best
        gesture's threshold plus ``per_frame - check`` (the threshold itself
        with the rule "own" or "calibrated"), so ``accepted`` is
        ``per_frame >= threshold`` (and the gesture moved).
    """

    label: str
    log_likelihoods: dict
    accepted: bool
    best_label: str
    per_frame: float = float("nan")
    threshold: float = float("nan")
    ranking: list = field(default_factory=list)
    check: float = float("nan")


class GestureRecognizer:
    """One HMM per gesture (or per training sample), scored by the Forward algorithm.

    scikit-learn style: every parameter is a keyword stored as it is given
    (``get_params`` / ``set_params``), checked when ``fit`` runs; ``fit``
    returns self; the named recipes come from :meth:`from_recipe`. The
    keyword defaults are the ``"default"`` recipe.

    Parameters
    ----------
    n_states, n_mix, covariance_type, n_iter, tol, min_covar
        The HMMs (see :class:`GaussianMixtureHMM`).
    topology : {"ergodic", "left-right"}
    max_skip : int
        With "left-right": how many states a step may jump over (0: stay or
        move to the next state; 1 also allows i -> i + 2, ...), a probabilistic
        DTW whose steps allow a performance up to ``max_skip + 1`` times faster.
    end_state : bool
        With "left-right": a score counts only the paths that reach the
        template's last state at the last frame (the whole template walked,
        as DTW aligns both ends); otherwise any final state.
    variance_floor : {"fixed", "noise"}
        "fixed": every variance at least ``min_covar``. "noise": also at least
        what the augmentation's noise model implies for the template's own
        sample, ``var(feature over the sample) / snr`` per feature (with one
        sample, EM cannot learn more than the copies show).
    n_frames, frame_step, n_components, standardize, normalize, derivatives
        The feature pipeline (see :class:`FeaturePipeline`); ``n_components``
        larger than the features available is clipped to them. ``n_frames``
        None keeps every gesture's duration (``frame_step`` samples a frame).
    states_per_frame : float or None
        Ties each template's states to its sample's duration: S = max(2,
        round(states_per_frame * T)) for a sample of T frames. None: always
        ``n_states``. (For scoring, templates are padded with unreachable
        states to a few common sizes, so that one batched Forward pass scores
        many of them; the scores do not change.)
    trim : bool
        Cut the still samples at both ends of the press window (a B press
        early or late) before anything else; see :func:`trim_still_ends`.
    n_copies, snr, noise, time_warp, rotation, amplitude
        Augmentation of every training sample (see :func:`augment`).
    augment_space : {"raw", "features"}
        Make the copies from the raw samples (the paper: noise on the
        accelerations) or from the sample's feature sequence (T, k), so that
        the SNR holds for every feature the HMM sees.
    templates : {"class", "sample"}
        One HMM per gesture from all its samples, or one per training sample.
    max_templates : int
        With "sample": the most templates a gesture keeps when :meth:`adapt`
        adds confirmed performances (the training samples always stay; the
        oldest adapted one goes first).
    threshold_rule : {"normalized", "own", "calibrated"}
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
    recipe : str or None, the recipe the parameters came from (:meth:`from_recipe`)
    """

    def __init__(self, *, n_states=32, n_mix=1, covariance_type="diag", topology="left-right",
                 max_skip=2, end_state=True, n_iter=5, tol=1e-2, min_covar=0.1,
                 variance_floor="fixed", n_frames=None, frame_step=2, states_per_frame=0.5,
                 n_components=None, standardize=False, normalize="none", derivatives=False,
                 trim=True, n_copies=10, snr=4.0, noise="gaussian",
                 time_warp=0.3, rotation=10.0, amplitude=0.2, augment_space="raw",
                 templates="sample", max_templates=10, threshold_rule="threshold-model",
                 rejection=0.5, rejection_slack=0.0,
                 random_state=0):
        self.n_states = n_states
        self.n_mix = n_mix
        self.covariance_type = covariance_type
        self.topology = topology
        self.max_skip = max_skip
        self.end_state = end_state
        self.n_iter = n_iter
        self.tol = tol
        self.min_covar = min_covar
        self.variance_floor = variance_floor
        self.n_frames = n_frames
        self.frame_step = frame_step
        self.states_per_frame = states_per_frame
        self.n_components = n_components
        self.standardize = standardize
        self.normalize = normalize
        self.derivatives = derivatives
        self.trim = trim
        self.n_copies = n_copies
        self.snr = snr
        self.noise = noise
        self.time_warp = time_warp
        self.rotation = rotation
        self.amplitude = amplitude
        self.augment_space = augment_space
        self.templates = templates
        self.max_templates = max_templates
        self.rejection = rejection
        self.rejection_slack = rejection_slack
        self.threshold_rule = threshold_rule
        self.random_state = random_state
        self.recipe = None
        self.groups: dict[str, str] = {}

    @classmethod
    def _parameter_names(cls) -> list[str]:
        import inspect

        return [name for name, parameter in inspect.signature(cls.__init__).parameters.items()
                if parameter.kind == parameter.KEYWORD_ONLY]

    def get_params(self, deep: bool = True) -> dict:
        """Every parameter of ``__init__`` with its current value."""
        return {name: getattr(self, name) for name in self._parameter_names()}

    def set_params(self, **params) -> "GestureRecognizer":
        """Change parameters (takes effect at the next ``fit``); returns self."""
        names = set(self._parameter_names())
        unknown = sorted(set(params) - names)
        if unknown:
            raise ValueError(f"unknown GestureRecognizer parameters: {unknown}; "
                             f"known: {sorted(names)}")
        for name, value in params.items():
            setattr(self, name, value)
        return self

    @property
    def settings(self) -> dict:
        """The parameters as a dict (read-only view of :meth:`get_params`)."""
        return self.get_params()

    @classmethod
    def from_recipe(cls, name: str = "default", **overrides) -> "GestureRecognizer":
        """The named recipe (``RECIPES``: "default", "paper", "size-invariant"),
        with any parameter overridden by keyword."""
        if name not in RECIPES:
            raise ValueError(f"recipe must be one of {sorted(RECIPES)}, got {name!r}")
        recognizer = cls(**RECIPES[name])
        recognizer.set_params(**overrides)
        recognizer.recipe = name
        return recognizer

    def _validate(self):
        if self.augment_space not in ("raw", "features"):
            raise ValueError(f"augment_space must be 'raw' or 'features', got {self.augment_space!r}")
        if self.augment_space == "features" and self.rotation:
            raise ValueError("rotation turns the remote's axes: it needs augment_space='raw'")
        if self.templates not in TEMPLATE_MODES:
            raise ValueError(f"templates must be one of {TEMPLATE_MODES}, got {self.templates!r}")
        if self.variance_floor not in VARIANCE_FLOORS:
            raise ValueError(f"variance_floor must be one of {VARIANCE_FLOORS}, "
                             f"got {self.variance_floor!r}")
        if int(self.max_skip) < 0 or (int(self.max_skip) and self.topology != "left-right"):
            raise ValueError(f"max_skip must be >= 0 and needs topology='left-right', got "
                             f"{self.max_skip} with {self.topology!r}")
        if self.threshold_rule not in THRESHOLD_RULES:
            raise ValueError(f"threshold_rule must be one of {THRESHOLD_RULES}, "
                             f"got {self.threshold_rule!r}")
        if self.threshold_rule == "threshold-model" and not (
                self.topology == "left-right" and self.covariance_type == "diag"
                and int(self.n_mix) == 1 and self.templates == "sample"):
            raise ValueError("threshold_rule='threshold-model' needs left-right templates of one "
                             "diagonal Gaussian per state, one per sample (topology='left-right', "
                             "covariance_type='diag', n_mix=1, templates='sample')")
        if int(self.max_templates) < 1:
            raise ValueError(f"max_templates must be >= 1, got {self.max_templates}")
        # checked here, not only by augment: a still sample gets no noise and
        # would let a bad snr through until a moving one came
        if int(self.n_copies) > 0 and self.noise != "none" and not (
                math.isfinite(float(self.snr)) and float(self.snr) > 0):
            raise ValueError(f"snr must be a positive number, got {self.snr}")

    def __repr__(self):
        changed = {k: v for k, v in self.get_params().items() if _DEFAULTS.get(k, object()) != v}
        text = ", ".join(f"{k}={v!r}" for k, v in changed.items())
        return f"GestureRecognizer({text})"

    # -------------------------------------------------------------- training
    def _prepare(self, gesture: np.ndarray) -> np.ndarray:
        return trim_still_ends(gesture) if self.trim else gesture

    def _n_states(self, n_frames: int) -> int:
        if self.states_per_frame is None:
            return int(self.n_states)
        return max(2, int(round(float(self.states_per_frame) * n_frames)))

    def _hmm(self, seed: int, n_frames: int) -> GaussianMixtureHMM:
        n_states = self._n_states(n_frames)
        model = GaussianMixtureHMM(n_states, int(self.n_mix), self.covariance_type,
                                   n_iter=int(self.n_iter), tol=float(self.tol),
                                   topology=self.topology, min_covar=float(self.min_covar),
                                   random_state=seed)
        if self.topology == "left-right" and int(self.max_skip) > 0:
            model.startprob_, model.transmat_ = skip_transitions(n_states, int(self.max_skip),
                                                                 n_frames)
            model.init_params = "mcw"
        return model

    def _copies(self, gesture: np.ndarray, seed: int) -> np.ndarray:
        """Feature sequences (C, T, k) of the augmented copies of one prepared gesture (n, d)."""
        if int(self.n_copies) <= 0:
            return []
        in_features = self.augment_space == "features"
        source = self.pipeline.transform([gesture])[0] if in_features else gesture
        kind = self.noise if source.var(axis=0).max() > 0 else "none"
        copies = augment(source, int(self.n_copies), float(self.snr), kind=kind, seed=seed,
                         time_warp_strength=float(self.time_warp),
                         rotation_deg=float(self.rotation) if gesture.shape[1] > 1 else 0.0,
                         amplitude=float(self.amplitude))
        return list(copies) if in_features else list(self.pipeline.transform(list(copies)))

    def _train_template(self, arrays: list[np.ndarray], seed: int, on_iteration=None):
        """One HMM from prepared samples (n, d) and their copies."""
        own = list(self.pipeline.transform(arrays))
        features = own + [copy for m, array in enumerate(arrays)
                          for copy in self._copies(array, seed * 7919 + m)]
        length = int(round(np.mean([f.shape[0] for f in own])))
        model = self._hmm(seed, length).fit(features, on_iteration=on_iteration)
        if self.variance_floor == "noise":
            own = np.concatenate(own)
            floor = np.maximum(own.var(axis=0) / float(self.snr), float(self.min_covar))
            if model.covariance_type == "diag":
                model.covars_ = np.maximum(model.covars_, floor)
            else:
                model.covars_ = model.covars_ + np.diag(np.maximum(floor - np.diag(
                    model.covars_.mean(axis=(0, 1))), 0.0))
        return model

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

        Template t of gesture c (its index in ``labels_``) is an HMM seeded
        ``random_state + 1000 * c + t``, trained on its samples' features and
        their copies; the copies of its m-th sample are seeded with that seed
        ``* 7919 + m``.

        Returns
        -------
        self
        """
        self._validate()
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
            samples[label] = [self._prepare(array) for array in arrays]
        widths = {array.shape[1] for arrays in samples.values() for array in arrays}
        if len(widths) != 1:
            raise ValueError(f"samples have different numbers of axes: {sorted(widths)}")
        originals = [array for label in labels for array in samples[label]]
        width = next(iter(widths)) * (2 if self.derivatives else 1)
        n_components = None if self.n_components is None else min(int(self.n_components), width)
        self.pipeline = FeaturePipeline(None if self.n_frames is None else int(self.n_frames),
                                        n_components, standardize=bool(self.standardize),
                                        normalize=self.normalize,
                                        derivatives=bool(self.derivatives),
                                        frame_step=int(self.frame_step)).fit(originals)
        self.labels_ = labels
        self._forget_banks()
        self.adapted_ = 0                               # adaptations since this fit (seeds)
        self.templates_, self.template_sources_, self.template_histories_ = {}, {}, {}
        self.samples_ = samples
        self.n_trained_ = {label: len(arrays) for label, arrays in samples.items()}
        for class_index, label in enumerate(labels):
            arrays = samples[label]
            groups = ([list(range(len(arrays)))] if self.templates == "class"
                      else [[i] for i in range(len(arrays))])
            models, histories = [], []
            for template_index, members in enumerate(groups):
                seed = int(self.random_state) + 1000 * class_index + template_index
                callback = None
                if on_iteration is not None and template_index == 0:
                    callback = (lambda label: lambda i, ll: on_iteration(label, i, ll))(label)
                model = self._train_template([arrays[m] for m in members], seed, callback)
                models.append(model)
                histories.append(list(model.history_))
            self.templates_[label] = models
            self.template_sources_[label] = groups
            self.template_histories_[label] = histories
        groups = getattr(vocabulary, "groups", None)
        if isinstance(groups, dict):
            self.groups = {str(k): str(v) for k, v in groups.items() if v and str(k) in labels}
        self._calibrate()
        return self

    def adapt(self, recording, label: str) -> "GestureRecognizer":
        """Learn from use: add a confirmed performance of ``label`` to its templates.

        Policy: with ``templates="sample"`` the performance becomes one more
        template of the gesture (trained like a training sample: itself and
        its copies). A gesture keeps at most ``max_templates`` templates: the
        samples it was trained on always stay, and once the limit is reached
        the oldest adapted performance makes room for the new one (the most
        recent performances follow how the person does it now). With
        ``templates="class"`` the gesture's one HMM is retrained on its
        training samples plus the kept performances. The feature pipeline
        (standardisation, PCA) stays as fitted; the rejection thresholds are
        calibrated again. The new template's copies and HMM are seeded with
        ``random_state + 1000 * c + 500 + k`` for the gesture's index c in
        ``labels_`` and the k-th adaptation of this recogniser (counted from
        when it was fitted or loaded), as ``fit``
        seeds template 0 of gesture c with ``random_state + 1000 * c``: the
        same adaptations give the same templates, each with copies of its own.
        Returns self.
        """
        self._check_fitted()
        label = str(label)
        if label not in self.labels_:
            raise ValueError(f"cannot adapt {label!r}: the recogniser knows "
                             f"{', '.join(self.labels_)} (train it with the new gesture instead)")
        array = self._prepare(gesture_array(recording))
        if array.shape[0] == 0:
            raise ValueError(f"cannot adapt {label!r} with an empty performance")
        expected = self.samples_[label][0].shape[1]
        if array.shape[1] != expected:
            raise ValueError(f"the performance has {array.shape[1]} axes, the gesture {expected}")
        kept = self.samples_[label]
        trained = self.n_trained_[label]
        limit = max(int(self.max_templates), trained)
        if len(kept) >= limit:
            if len(kept) > trained:
                del kept[trained]                       # the oldest adapted performance
            else:
                return self                             # no room beside the training samples
        kept.append(array)
        class_index = self.labels_.index(label)
        self.adapted_ = getattr(self, "adapted_", 0) + 1
        seed = int(self.random_state) + 1000 * class_index + 500 + self.adapted_
        if self.templates == "class":
            model = self._train_template(kept, seed)
            self.templates_[label] = [model]
            self.template_sources_[label] = [list(range(len(kept)))]
            self.template_histories_[label] = [list(model.history_)]
        else:
            models = self.templates_[label]
            if len(models) >= len(kept):                # one was dropped above
                del models[trained]
                del self.template_histories_[label][trained]
            model = self._train_template([array], seed)
            models.append(model)
            self.template_histories_[label].append(list(model.history_))
            self.template_sources_[label] = [[i] for i in range(len(kept))]
        self._forget_banks()
        self._calibrate()
        return self

    def _forget_banks(self):
        """Drop the scoring structures made from the templates (they changed)."""
        self._bank = self._bank_one_size = self._poses = None
        self._template_banks = {}
        self.__dict__.pop("_chain_bank", None)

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
            raise NotFittedError("GestureRecognizer is not fitted: call fit() or load() first")

    # --------------------------------------------------------------- scoring
    def _template_scores(self, features) -> dict[str, np.ndarray]:
        """label -> (n_templates, N) log-likelihoods of features (N, T, k) or a
        list of (T_i, k) (sequences of one length are scored together)."""
        # A few sequences (one recognition): every template padded to one size,
        # one Forward loop; many (evaluations, calibration): sizes bucketed, so
        # that short templates do not pay for the longest one.
        few = len(features) <= _FEW_SEQUENCES
        key = "_bank_one_size" if few else "_bank"
        bank = self.__dict__.get(key)
        if bank is None:
            bank = _padded_bank([model for label in self.labels_ for model in self.templates_[label]],
                                one_size=few)
            setattr(self, key, bank)
        scores = self._score_list(bank, features, self._ends())
        out, start = {}, 0
        for label in self.labels_:
            count = len(self.templates_[label])
            out[label] = scores[start:start + count]
            start += count
        return out

    def _ends(self) -> bool:
        return bool(self.end_state) and self.topology == "left-right"

    @staticmethod
    def _score_list(bank: ModelBank, features, end_in_last_state: bool = False) -> np.ndarray:
        """(K, N) scores of (N, T, k) or of a list of (T_i, k) of any lengths."""
        if isinstance(features, np.ndarray) and features.ndim == 3:
            return bank.score(features, end_in_last_state=end_in_last_state)
        scores = np.empty((bank.n_models, len(features)))
        lengths = np.array([f.shape[0] for f in features])
        for length in np.unique(lengths):
            columns = np.flatnonzero(lengths == length)
            scores[:, columns] = bank.score(np.stack([features[i] for i in columns]),
                                            end_in_last_state=end_in_last_state)
        return scores

    def features(self, gestures):
        """The pipeline's features of gestures (Recordings or arrays): (N, T, k),
        or a list of (T_i, k) when ``n_frames`` is None and the lengths differ."""
        self._check_fitted()
        return self.pipeline.transform([self._prepare(gesture_array(g)) for g in gestures])

    def score_many(self, gestures) -> np.ndarray:
        """log P(O | lambda) of each gesture under each label (best template):
        shape (N, n_labels), columns in the order of ``labels_``."""
        return self._scores_and_lengths(gestures)[0]

    def _scores_and_lengths(self, gestures, per_template_out=None, prepared=None):
        if prepared is None:
            features = self.features(gestures)
        else:
            self._check_fitted()
            features = self.pipeline.transform(prepared)
        per_template = self._template_scores(features)
        if per_template_out is not None:
            per_template_out.update(per_template)
        lengths = np.array([f.shape[0] for f in features], dtype=np.float64)
        return (np.stack([per_template[label].max(axis=0) for label in self.labels_], axis=1),
                lengths)

    def _scores_with_checks(self, prepared):
        """For a few prepared gestures: the (N, n_labels) scores, lengths (N,)
        and the normalized checks (N,). Every template scores the gesture in
        one Forward pass (the templates laid end to end, :class:`ChainBank`,
        or padded to one size when they are not left-right one-Gaussian
        chains); then the best label's best template scores the gesture
        matched to its sample (:func:`match_poses`), the check."""
        chain = self._chain()
        poses = self.__dict__.get("_poses")
        if poses is None:
            found = [pose_of(self._template_sample(label, t)) for label in self.labels_
                     for t in range(len(self.templates_[label]))]
            poses = self._poses = (np.array([m for m, _ in found]), np.array([z for _, z in found]))
        spans, start = [], 0
        for label in self.labels_:
            spans.append((start, start + len(self.templates_[label])))
            start = spans[-1][1]
        span_starts = np.array([a for a, _ in spans])
        ends = self._ends()
        affine = self.pipeline.normalize == "none" and not self.pipeline.derivatives
        scores = np.empty((len(prepared), len(self.labels_)))
        lengths, checks = np.empty(len(prepared)), np.empty(len(prepared))
        for row, array in enumerate(prepared):
            if affine:
                frames = self.pipeline.resampled(array)
                plain_features = self.pipeline.project(frames)
            else:
                plain_features = self.pipeline.transform([array])[0]
            plain = chain.score(plain_features, end_in_last_state=ends) if chain else None
            if plain is None:
                plain = self._score_list(self._one_size_bank(), [plain_features], ends)[:, 0]
            lengths[row] = plain_features.shape[0]
            scores[row] = np.maximum.reduceat(plain, span_starts)
            a, b = spans[int(np.argmax(scores[row]))]
            template = a + int(np.argmax(plain[a:b]))
            pose = (poses[0][template:template + 1], poses[1][template:template + 1])
            if affine:
                # the map is affine per frame: apply it to the resampled frames
                matched = self.pipeline.project(pose_maps(array, *pose)(frames)[0])
            else:
                matched = self.pipeline.transform([match_poses(array, *pose)[0]])[0]
            if self.threshold_rule == "threshold-model":
                checks[row] = self._against_threshold_model(matched, template)
                continue
            check = (chain.score(matched, end_in_last_state=ends, templates=(template, template + 1))
                     if chain else None)
            if check is None:
                label = self.labels_[int(np.argmax(scores[row]))]
                check = self._score_list(self._single_bank(label, template - a), [matched], ends)[0]
            checks[row] = float(check[0]) / lengths[row]
        return scores, lengths, checks

    def _against_threshold_model(self, matched: np.ndarray, template: int) -> float:
        """Per frame, log P(matched | template) - log P(matched | threshold
        model) for features (T, k); ``template`` counts over every label's
        templates in order."""
        own, threshold = self._chain().score_with_threshold(matched, template,
                                                            end_in_last_state=self._ends())
        return (own - threshold) / matched.shape[0]

    def _threshold_checks(self, arrays, labels, templates) -> np.ndarray:
        """:meth:`_against_threshold_model` of prepared gestures (n, d), each
        held like its template's sample and made its size."""
        offsets, start = {}, 0
        for label in self.labels_:
            offsets[label] = start
            start += len(self.templates_[label])
        out = np.empty(len(arrays))
        for index, (array, label, template) in enumerate(zip(arrays, labels, templates)):
            sample = self._template_sample(label, template)
            features = self.pipeline.transform([match_pose(array, sample)])[0]
            out[index] = self._against_threshold_model(features, offsets[label] + template)
        return out

    def _chain(self):
        """The templates as one :class:`ChainBank` (None when they are not
        left-right one-Gaussian chains), made once."""
        if "_chain_bank" not in self.__dict__:
            models = [model for label in self.labels_ for model in self.templates_[label]]
            self._chain_bank = ChainBank(models) if chainable(models) else None
        return self._chain_bank

    def _one_size_bank(self) -> ModelBank:
        bank = self.__dict__.get("_bank_one_size")
        if bank is None:
            bank = self._bank_one_size = _padded_bank(
                [model for label in self.labels_ for model in self.templates_[label]], one_size=True)
        return bank

    def _single_bank(self, label: str, template: int) -> ModelBank:
        banks = self.__dict__.setdefault("_template_banks", {})
        bank = banks.get((label, template))
        if bank is None:
            bank = banks[(label, template)] = ModelBank([self.templates_[label][template]])
        return bank

    def _template_sample(self, label: str, template: int) -> np.ndarray:
        """The prepared sample (n, d) a template was trained on (its first one)."""
        return self.samples_[label][self.template_sources_[label][template][0]]

    def normalized_scores(self, gestures, labels, templates) -> np.ndarray:
        """Per-frame log-likelihood of each gesture under one template, after the
        gesture is held like that template's sample and made its size
        (:func:`match_pose`): shape (N,). ``labels`` and ``templates`` give, per
        gesture, the gesture label and the index of its template."""
        arrays = [self._prepare(gesture_array(g)) for g in gestures]
        return self._normalized_scores(arrays, labels, templates)

    def _normalized_scores(self, arrays, labels, templates) -> np.ndarray:
        """:meth:`normalized_scores` of prepared gestures (n, d)."""
        out = np.empty(len(arrays))
        groups: dict[tuple, list[int]] = {}
        for index, key in enumerate(zip(labels, templates)):
            groups.setdefault((str(key[0]), int(key[1])), []).append(index)
        for (label, template), members in groups.items():
            bank = self._single_bank(label, template)
            sample = self._template_sample(label, template)
            features = self.pipeline.transform([match_pose(arrays[i], sample) for i in members])
            scores = self._score_list(bank, features, self._ends())[0]
            out[members] = scores / np.array([f.shape[0] for f in features], dtype=np.float64)
        return out

    def _calibrate(self):
        samples = self.samples_
        owners = [(label, index) for label in self.labels_ for index in range(len(samples[label]))]
        features = self.pipeline.transform([samples[label][i] for label, i in owners])
        T = np.array([f.shape[0] for f in features], dtype=np.float64)
        per_template = self._template_scores(features)
        self.thresholds_ = {}
        if self.threshold_rule == "threshold-model":
            # the check is already a ratio against the threshold model
            self.thresholds_ = {label: -float(self.rejection_slack) for label in self.labels_}
            return
        if self.threshold_rule in ("own", "normalized"):
            # A sample held like itself and of its own size is unchanged by
            # match_pose: both rules start from the sample's own score.
            for label in self.labels_:
                own = [per_template[label][:, column].max() / T[column]
                       for column, (owner, _) in enumerate(owners) if owner == label]
                self.thresholds_[label] = float(min(own)) - float(self.rejection_slack)
            return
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
            fresh = [copy for index, array in enumerate(samples[label])
                     for copy in self._copies(array, 10_000_019 + 1000 * class_index + index)]
            if fresh:
                own = self._score_list(_padded_bank(self.templates_[label]), fresh, self._ends())
                positives.extend(own.max(axis=0) / np.array([f.shape[0] for f in fresh]))
            worst_positive = float(min(positives))
            threshold = worst_positive - float(self.rejection_slack)
            if negatives:
                best_negative = float(max(negatives))
                between = best_negative + float(self.rejection) * (worst_positive - best_negative)
                threshold = min(threshold, between)
            self.thresholds_[label] = threshold

    def predict_many(self, gestures) -> list[Prediction]:
        """:meth:`predict` for several gestures at once (one batch per template).
        A gesture without any movement is never accepted."""
        self._check_fitted()
        raw = [gesture_array(g) for g in gestures]
        if not raw:  # nothing to score (the feature pipeline refuses an empty batch)
            return []
        prepared = [self._prepare(array) for array in raw]
        matched = self.threshold_rule in ("normalized", "threshold-model")
        if matched and 0 < len(raw) <= _FEW_SEQUENCES:
            scores, lengths, checks = self._scores_with_checks(prepared)
            orders = np.argsort(-scores, axis=1, kind="stable")
            best_labels = [self.labels_[int(order[0])] for order in orders]
        else:
            per_template = {}
            scores, lengths = self._scores_and_lengths(raw, per_template, prepared)
            orders = np.argsort(-scores, axis=1, kind="stable")
            best_labels = [self.labels_[int(order[0])] for order in orders]
            checks = scores[np.arange(len(raw)), orders[:, 0]] / lengths if raw else []
            if matched and raw:
                best_templates = [int(np.argmax(per_template[label][:, column]))
                                  for column, label in enumerate(best_labels)]
                checks = (self._threshold_checks(prepared, best_labels, best_templates)
                          if self.threshold_rule == "threshold-model" else
                          self._normalized_scores(prepared, best_labels, best_templates))
        predictions = []
        for row, T, array, order, best, check in zip(scores, lengths, raw, orders,
                                                     best_labels, checks):
            per_frame = float(row[order[0]] / T)
            # The line per_frame must reach: the gesture's threshold, moved by how
            # far the check's score lies from the plain one (zero with the rules
            # "own" and "calibrated"), so that per_frame >= threshold exactly
            # when the gesture is accepted.
            threshold = float(self.thresholds_[best]) + (per_frame - float(check))
            accepted = bool(math.isfinite(per_frame) and math.isfinite(float(check))
                            and float(check) >= float(self.thresholds_[best])
                            and not is_motionless(array))
            predictions.append(Prediction(
                label=best if accepted else UNKNOWN,
                log_likelihoods={label: float(value) for label, value in zip(self.labels_, row)},
                accepted=accepted, best_label=best, per_frame=per_frame, threshold=threshold,
                ranking=[self.labels_[int(i)] for i in order], check=float(check)))
        return predictions

    def predict(self, recording) -> Prediction:
        """Recognise one gesture (a Recording, its press window is used, or an (n, d) array)."""
        return self.predict_many([recording])[0]

    # ----------------------------------------------------------- persistence
    def _state(self) -> dict:
        self._check_fitted()
        pipeline = self.pipeline.get_state()
        return {
            "format": FORMAT_NAME, "version": FORMAT_VERSION,
            "config": self.recipe or "custom", "random_state": int(self.random_state),
            "settings": self.get_params(),
            "labels": list(self.labels_), "groups": dict(self.groups),
            "samples": {label: list(self.samples_[label]) for label in self.labels_},
            "n_trained": {label: int(self.n_trained_[label]) for label in self.labels_},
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
            params = dict(state["settings"])
            unknown = sorted(set(params) - set(cls._parameter_names()))
            missing = sorted(set(cls._parameter_names()) - set(params))
            if missing:
                raise ValueError(f"settings: missing field {missing[0]!r}")
            if unknown:
                raise ValueError(f"settings: unknown field {unknown[0][:40]!r}")
            if params.get("n_frames") != state["pipeline"]["n_frames"]:
                raise ValueError("settings.n_frames: differs from pipeline.n_frames")
            recognizer = cls().set_params(**params)
            recognizer._validate()
            recognizer.recipe = state["config"] if state["config"] in RECIPES else None
            recognizer.labels_ = [str(label) for label in state["labels"]]
            recognizer.samples_ = {label: [np.asarray(a, dtype=np.float64).reshape(len(a), -1)
                                           for a in state["samples"][label]]
                                   for label in recognizer.labels_}
            recognizer.n_trained_ = {label: int(state["n_trained"][label])
                                     for label in recognizer.labels_}
            recognizer.groups = {str(k): str(v) for k, v in state["groups"].items()}
            recognizer.thresholds_ = {str(k): float(v) for k, v in state["thresholds"].items()}
            recognizer.pipeline = FeaturePipeline.from_state(state["pipeline"])
            recognizer.templates_, recognizer.template_sources_ = {}, {}
            recognizer.template_histories_ = {}
            for label in recognizer.labels_:
                entries = state["templates"][label]
                recognizer.templates_[label] = [
                    GaussianMixtureHMM.from_parameters(
                        **entry["parameters"], n_iter=int(params["n_iter"]),
                        topology=entry["topology"], min_covar=float(entry["min_covar"]))
                    for entry in entries]
                recognizer.template_sources_[label] = [list(e["members"]) for e in entries]
                recognizer.template_histories_[label] = [list(e["history"]) for e in entries]
        except (KeyError, TypeError, ValueError) as error:
            message = str(error).splitlines()[0][:200] if str(error) else type(error).__name__
            raise ModelFileError(f"{path}: {message}") from None
        return recognizer



# ------------------------------------------------------------ model helpers
def skip_transitions(n_states: int, max_skip: int, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """Start (S,) and transition (S, S) probabilities of a left-right chain
    whose steps stay, advance one state or jump over up to ``max_skip``
    states. The chain starts in its first state; the probability to stay is
    set so that T frames walk through S states on average (as the plain
    left-right start), the rest is shared by the forward steps, the longest
    jumps least likely (weights 1, 1/2, 1/4, ...). EM keeps the zeros."""
    S = int(n_states)
    stay = float(np.clip(1.0 - S / max(float(n_frames), 1.0), 0.5, 0.95))
    weights = 0.5 ** np.arange(int(max_skip) + 1)
    transmat = np.zeros((S, S))
    for state in range(S):
        reach = weights[:S - 1 - state]
        transmat[state, state] = stay if reach.size else 1.0
        if reach.size:
            transmat[state, state + 1:state + 1 + reach.size] = (1.0 - stay) * reach / reach.sum()
    return np.eye(S)[0], transmat


# Up to this many sequences are scored with every template padded to one size.
_FEW_SEQUENCES = 4
# Template sizes the scoring pads to (powers of 2 and 1.5 times them).
_STATE_BUCKETS = sorted({int(b) for k in range(1, 12) for b in (2 ** k, 1.5 * 2 ** k)})


def _padded(model: GaussianMixtureHMM, n_states: int) -> GaussianMixtureHMM:
    """The same left-right model with ``n_states - S`` unreachable states put
    before its own (start probability 0, no transition into them; emissions
    copied from its first state so that they never dominate the scaling):
    every score, also with the end in the last state, is unchanged."""
    S = model.n_states
    extra = n_states - S
    if extra <= 0:
        return model
    startprob = np.concatenate([np.zeros(extra), model.startprob_])
    transmat = np.zeros((n_states, n_states))
    transmat[:extra, :extra] = np.eye(extra)
    transmat[extra:, extra:] = model.transmat_

    def front(values):
        return np.concatenate([np.repeat(values[:1], extra, axis=0), values])

    return GaussianMixtureHMM.from_parameters(startprob, transmat, front(model.weights_),
                                              front(model.means_), front(model.covars_),
                                              covariance_type=model.covariance_type)


def _padded_bank(models, one_size: bool = False) -> ModelBank:
    """A ModelBank of the models, left-right ones of different sizes padded to
    the next size of ``_STATE_BUCKETS`` (one batched Forward pass per size
    instead of one per template), or with ``one_size`` all to the largest
    (one pass in all)."""
    sizes = {model.n_states for model in models}
    if len(sizes) == 1 or any(np.any(np.tril(model.transmat_, -1)) for model in models):
        return ModelBank(models)
    if one_size:
        largest = max(sizes)
        return ModelBank([_padded(model, largest) for model in models])
    def bucket(S):
        return next((b for b in _STATE_BUCKETS if b >= S), S)
    return ModelBank([_padded(model, bucket(model.n_states)) for model in models])


def match_pose(gesture: np.ndarray, sample: np.ndarray) -> np.ndarray:
    """The gesture (n, d) held like the sample (m, d) and made its size.

    Over a press window that starts and ends at rest the movement's
    acceleration averages to about zero (the hand's velocity returns to zero),
    so a 3-axis gesture's mean reading is gravity in the remote's frame: the
    shortest rotation taking the gesture's mean direction onto the sample's is
    the change of tilt, and it turns the whole gesture. Then the movement about
    the mean is scaled to the sample's RMS size. A sample matched to itself is
    unchanged. Other axis counts are only scaled; a still gesture keeps its size.
    """
    sample = np.asarray(sample, dtype=np.float64)
    mean, size = pose_of(sample)
    return match_poses(gesture, mean[None], size[None])[0]


def pose_of(sample: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A sample's (n, d) mean reading (d,) and RMS size of its movement about it ()."""
    sample = np.asarray(sample, dtype=np.float64)
    mean = sample.mean(axis=0)
    return mean, np.sqrt(np.mean(np.sum((sample - mean) ** 2, axis=1)))


def match_poses(gesture: np.ndarray, means: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """:func:`match_pose` against K samples given by their :func:`pose_of`:
    means (K, d) and sizes (K,); returns (K, n, d)."""
    gesture = np.asarray(gesture, dtype=np.float64)
    if gesture.shape[0] == 0:
        return np.broadcast_to(gesture, (len(means),) + gesture.shape).copy()
    return pose_maps(gesture, means, sizes)(gesture)


def pose_maps(gesture: np.ndarray, means: np.ndarray, sizes: np.ndarray):
    """The K maps of :func:`match_poses` for this gesture (n, d), as one
    function of frames (..., T, d) -> (K, ..., T, d). Each is affine per
    frame (a rotation and a scaling about the gesture's mean), so it may be
    applied to the gesture's resampled frames instead of its samples (a
    spline through the samples reproduces affine maps of them)."""
    gesture = np.asarray(gesture, dtype=np.float64)
    means = np.asarray(means, dtype=np.float64)
    K, d = means.shape
    mean = gesture.mean(axis=0)
    rotation = np.zeros((K, d, d))
    rotation[:, np.arange(d), np.arange(d)] = 1.0
    if d == 3 and K == 1:
        rotation[0] = _shortest_arc(mean, means[0])
    elif d == 3:
        norm = float(np.sqrt(mean @ mean))
        norms = np.sqrt((means * means).sum(axis=1))
        turn = norms > 1e-9
        if norm > 1e-9 and turn.all():
            rotation = shortest_arc_matrices(mean / norm, means / norms[:, None])
        elif norm > 1e-9 and turn.any():
            rotation[turn] = shortest_arc_matrices(mean / norm, means[turn] / norms[turn, None])
    centred = gesture - mean
    size = float(np.sqrt((centred * centred).sum() / len(gesture)))        # rotations keep it
    sizes = np.asarray(sizes, dtype=np.float64)
    factor = np.where((sizes > 1e-9) & (size > 1e-9), sizes / max(size, 1e-300), 1.0)
    linear = np.swapaxes(rotation, 1, 2) * factor[:, None, None]             # x -> x @ linear
    moved = rotation @ mean                                                  # R mean, (K, d)

    def apply(frames):
        frames = np.asarray(frames, dtype=np.float64)
        lead = frames.shape[:-2]
        flat = (frames - mean).reshape(-1, d)                                # (F, d)
        out = flat @ linear + moved[:, None, :]                              # (K, F, d)
        return out.reshape((K,) + lead + frames.shape[-2:])

    return apply


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (3, 3) turning the direction of a (3,) onto b's
    (the identity when either is about zero): :func:`shortest_arc_matrices`
    for one pair, in plain floats (one recognition needs one)."""
    ax, ay, az = (float(v) for v in a)
    bx, by, bz = (float(v) for v in b)
    na, nb = math.sqrt(ax * ax + ay * ay + az * az), math.sqrt(bx * bx + by * by + bz * bz)
    if na <= 1e-9 or nb <= 1e-9:
        return np.eye(3)
    return shortest_arc_matrices(np.array([ax, ay, az]) / na, np.array([bx, by, bz]) / nb) \
        if (ax * bx + ay * by + az * bz) / (na * nb) < -1.0 + 1e-9 else _arc_matrix(
            ax / na, ay / na, az / na, bx / nb, by / nb, bz / nb)


def _arc_matrix(ax, ay, az, bx, by, bz) -> np.ndarray:
    """The rotation of the half-way quaternion (a x b, 1 + a . b) for unit a, b."""
    x, y, z = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    w = 1.0 + ax * bx + ay * by + az * bz
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


# Still ends: a sample belongs to the movement once the acceleration differs
# from the reading at the press (the remote at rest, gravity only) by more than
# STILL_G, or, at the other end, from the reading at the release.
STILL_G = 0.08


def trim_still_ends(gesture: np.ndarray, still_g: float = STILL_G, keep: int = 2) -> np.ndarray:
    """The gesture (n, d) without the still samples at its ends (B pressed
    before the hand moved, released after it stopped); ``keep`` still samples
    stay on each side. Short or entirely still gestures come back unchanged."""
    gesture = np.asarray(gesture, dtype=np.float64)
    n = gesture.shape[0]
    if n < 8:
        return gesture
    head = np.sort(gesture[:3], axis=0)[1]            # the median of three
    tail = np.sort(gesture[-3:], axis=0)[1]
    moving_from_start = np.flatnonzero(np.abs(gesture - head).max(axis=1) > still_g)
    moving_from_end = np.flatnonzero(np.abs(gesture - tail).max(axis=1) > still_g)
    if moving_from_start.size == 0 or moving_from_end.size == 0:
        return gesture
    first = max(int(moving_from_start[0]) - keep, 0)
    last = min(int(moving_from_end[-1]) + keep + 1, n)
    if last - first < max(8, n // 4):
        return gesture
    return gesture[first:last]
