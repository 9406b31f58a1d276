"""The one session state every panel of the workbench reads and writes.

A ``SessionState`` is a traitlets model: panels observe the traits they depend
on and set the ones they produce, so the steps stay in the paper's order
without knowing about each other (record -> augment -> features -> train ->
recognize -> exaggerate -> mesh -> camera and export). Nothing here imports a
widget library; the panels (``workbench.ui.panels``) are thin views on it.

Traits holding arrays or stage objects are ``Any``: a new value must be
*assigned* (not mutated in place) for observers to fire, which is also how the
stages work (they return new objects).
"""

from __future__ import annotations

from traitlets import Any, Bool, Dict, Float, HasTraits, Int, List, TraitError, Unicode, validate

from workbench.adaptation.camera import CAMERA_SIDES, DEFAULT_CAMERA_SIDE
from workbench.mesh.deform import DEFAULT_EXPANSION, EXPANSION_RANGE
from workbench.motion.bodymap import DEFAULT_GROUP, GROUP_NAMES
from workbench.pipeline.core import METHODS
from workbench.recognition.augment import NOISE_KINDS

_CHOICES = {"noise_kind": NOISE_KINDS, "method": METHODS, "order_group": GROUP_NAMES,
            "camera_side": CAMERA_SIDES}


class SessionState(HasTraits):
    """Everything one workbench session knows, step by step."""

    # -- Record -----------------------------------------------------------------
    recordings_dir = Unicode(
        help="Folder where every recording is saved the moment it ends (and loaded from at start).")
    recordings = List(
        help="Recordings made (or reloaded from recordings_dir) in this session, oldest first.")
    recording_paths = List(
        help="The file of each of ``recordings`` (same order), or None for one never saved.")
    vocabulary = Dict(
        help="Training vocabulary: gesture label -> list of Recording (the bundled ones plus yours).")
    test_vocabulary = Dict(
        help="Held-out repetitions: gesture label -> list of Recording, for the confusion matrix.")
    limb_groups = Dict(
        help="Gesture label -> the limb group it selects (one of GROUP_NAMES).")

    # -- Augment ------------------------------------------------------------------
    noise_kind = Unicode("gaussian", help="Noise distribution added to make copies: 'gaussian' or 'uniform'.")
    snr = Float(4.0, help="Signal-to-noise ratio of the copies: signal variance / noise variance "
                          "(the paper finds about 4 works best).")
    n_copies = Int(20, help="How many noisy copies each recorded sample gets.")

    # -- Features ----------------------------------------------------------------
    n_frames = Int(40, help="Length every sample is resampled to (cubic spline) before PCA "
                            "(Mantyjarvi et al. use 40).")
    n_components = Int(0, help="Number of PCA components kept as features; 0 keeps them all (the "
                                "recognizer's n_components=None).")
    pipeline = Any(None, allow_none=True, help="The fitted FeaturePipeline, or None.")

    # -- Train -------------------------------------------------------------------
    recognizer_config = Unicode("default", help="The recognizer's base settings, a name in "
                                                "workbench.recognition.recognizer.CONFIGS ('paper': "
                                                "the paper's 3 states x 3 mixtures).")
    n_states = Int(3, help="Hidden states per gesture HMM (the paper uses 3).")
    n_mixtures = Int(3, help="Gaussian components per hidden state (the paper uses 3).")
    n_iterations = Int(20, help="Baum-Welch iterations per gesture model.")
    recognizer = Any(None, allow_none=True, help="The trained GestureRecognizer, or None.")
    training_curves = Dict(help="Gesture label -> log-likelihood after each Baum-Welch iteration.")
    confusion = Any(None, allow_none=True,
                    help="dict(labels=[...], matrix=(L, L) int array) on the test repetitions, or None.")

    # -- Recognize ---------------------------------------------------------------
    performed = Any(None, allow_none=True, help="The Recording last performed or replayed to recognize.")
    prediction = Any(None, allow_none=True, help="The recognizer's Prediction for it, or None.")
    measurement = Any(None, allow_none=True, help="Its Measurement (magnitude, duration), or None.")
    order_group = Unicode(DEFAULT_GROUP, help="Exaggeration order: the limb group to exaggerate.")
    order_magnitude = Float(2.0, help="Exaggeration order: the magnitude B, the peak of F(t).")
    order_start = Float(0.0, help="Exaggeration order: start time in the clip, seconds.")
    order_duration = Float(1.0, help="Exaggeration order: duration in seconds.")
    order_ready = Bool(False, help="True once an order exists (from a gesture or set by hand).")

    # -- Exaggerate --------------------------------------------------------------
    clip = Any(None, allow_none=True, help="The Motion being exaggerated, or None.")
    clip_positions = Any(None, allow_none=True, help="Its joint positions, array (F, J, 3) in file units.")
    body_map = Any(None, allow_none=True, help="The clip's BodyMap (segments and limb groups).")
    method = Unicode("paper", help="'paper' (quadratic F(t)), 'smooth', or 'caf' (Cartoon Animation Filter).")
    exaggerated = Any(None, allow_none=True,
                      help="The ExaggerationResult before the ground constraint, or None (for comparison).")
    ground_result = Any(None, allow_none=True, help="The GroundResult of the ground constraint, or None (off).")
    negative_factor = Any(None, allow_none=True, help="Where F(t) < 0 (the pipeline's NegativeFactor), or None.")
    result = Any(None, allow_none=True,
                 help="The final ExaggerationResult, after the ground constraint when it is on; the mesh, "
                      "the camera and the exports all use it.")

    # -- Mesh --------------------------------------------------------------------
    expansion = Float(DEFAULT_EXPANSION, help="Expansion factor F of MS_i = magnitude + i * F (paper: 1.2 to 3.3).")

    # -- Camera and export -------------------------------------------------------
    ground = Bool(True, help="Apply the ground constraint (no joint under the floor).")
    camera_distance = Float(3.0, help="Distance from the center of view to the camera, meters.")
    camera_weighted = Bool(False, help="The size-weighted view direction (big links and fast motions count more).")
    camera_side = Unicode(DEFAULT_CAMERA_SIDE, help="'facing': the camera on the side the character faces; "
                                                    "'paper': the paper's D = -S/|S| as it comes.")
    camera = Any(None, allow_none=True, help="The automatic CameraPlacement, or None.")
    exports = List(help="Paths of the files exported in this session.")

    @validate(*_CHOICES)
    def _check_choice(self, proposal):
        name, choices = proposal["trait"].name, _CHOICES[proposal["trait"].name]
        if proposal["value"] not in choices:
            raise TraitError(f"{name} must be one of {choices}, got {proposal['value']!r}")
        return proposal["value"]

    @validate("snr", "camera_distance")
    def _check_positive(self, proposal):
        if not proposal["value"] > 0:
            raise TraitError(f"{proposal['trait'].name} must be positive, got {proposal['value']}")
        return proposal["value"]

    @validate("n_copies", "n_frames", "n_components", "n_states", "n_mixtures", "n_iterations")
    def _check_counts(self, proposal):
        smallest = 0 if proposal["trait"].name in ("n_copies", "n_components") else 1
        if proposal["value"] < smallest:
            raise TraitError(f"{proposal['trait'].name} must be >= {smallest}, got {proposal['value']}")
        return proposal["value"]

    @validate("limb_groups")
    def _check_limb_groups(self, proposal):
        bad = {k: v for k, v in proposal["value"].items() if v not in GROUP_NAMES}
        if bad:
            raise TraitError(f"limb groups must be among {GROUP_NAMES}; got {bad}")
        return proposal["value"]

    @validate("expansion")
    def _check_expansion(self, proposal):
        low, high = EXPANSION_RANGE
        if not low <= proposal["value"] <= high:
            raise TraitError(f"expansion must be within [{low}, {high}], got {proposal['value']}")
        return proposal["value"]

    def add_recording(self, recording, path=None) -> None:
        """Append a recording (saved as ``path``) and add it to the training
        vocabulary under its label."""
        with self.hold_trait_notifications():
            self.recording_paths = [*self.saved_paths(), None if path is None else str(path)]
            self.recordings = [*self.recordings, recording]
            self._add_to_vocabulary(recording)

    def saved_paths(self) -> list:
        """The file of each recording (``recording_paths``, one entry per recording)."""
        # One entry per recording, whoever appended to ``recordings`` directly.
        paths = list(self.recording_paths)[:len(self.recordings)]
        return paths + [None] * (len(self.recordings) - len(paths))

    def _index(self, recording) -> int:
        for index, kept in enumerate(self.recordings):
            if kept is recording:
                return index
        raise ValueError("that recording is not in this session")

    def _remove_from_vocabulary(self, recording) -> None:
        if recording.label not in self.vocabulary:
            return
        vocabulary = dict(self.vocabulary)
        kept = [item for item in vocabulary[recording.label] if item is not recording]
        if kept:
            vocabulary[recording.label] = kept
        else:
            del vocabulary[recording.label]
        self.vocabulary = vocabulary

    def replace_recording(self, old, new, path=None) -> None:
        """Put ``new`` (saved as ``path``) where the session's recording ``old``
        was (for example relabelled): in the list and in the vocabulary."""
        index = self._index(old)
        with self.hold_trait_notifications():
            paths = self.saved_paths()
            paths[index] = None if path is None else str(path)
            recordings = list(self.recordings)
            recordings[index] = new
            self._remove_from_vocabulary(old)
            self.recording_paths, self.recordings = paths, recordings
            self._add_to_vocabulary(new)

    def remove_recording(self, recording) -> None:
        """Take the session's recording out of the list and the vocabulary."""
        index = self._index(recording)
        with self.hold_trait_notifications():
            paths = self.saved_paths()
            del paths[index]
            self._remove_from_vocabulary(recording)
            self.recording_paths = paths
            self.recordings = [r for i, r in enumerate(self.recordings) if i != index]

    def _add_to_vocabulary(self, recording) -> None:
        if recording.label:
            vocabulary = dict(self.vocabulary)
            vocabulary[recording.label] = [*vocabulary.get(recording.label, []), recording]
            self.vocabulary = vocabulary
            if recording.label not in self.limb_groups:
                self.limb_groups = {**self.limb_groups, recording.label: DEFAULT_GROUP}
