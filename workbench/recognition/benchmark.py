"""Speed measurements behind ``workbench bench``.

1. Baum-Welch here against hmmlearn's GMMHMM on the same data, in the same
   process, from the same initial parameters, for the same number of
   iterations (no early stop): by default 10 gestures x 50 sequences x 40 frames
   x 3 features, 3 states x 3 full-covariance mixtures. Both compute the same
   updates (``covariance_centre="previous"`` is hmmlearn's), so the final
   log-likelihoods are reported too and must agree.
2. Training the default recogniser on a 10-gesture one-sample vocabulary
   (median of three fits after a first one that pays the one-off imports).
3. Recognising one gesture (resample + PCA + every gesture's Forward pass),
   median of 30 after a warm-up.

hmmlearn is a test-only dependency: without it the command says how to get it.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from workbench.recognition.hmm import GaussianMixtureHMM

__all__ = ["make_gesture_data", "run_benchmark"]


def make_gesture_data(n_gestures=10, n_sequences=50, n_frames=40, n_features=3, seed=0):
    """Synthetic feature sequences, one smooth random template per gesture plus
    noise: array (n_gestures, n_sequences, n_frames, n_features)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_frames)
    data = np.empty((n_gestures, n_sequences, n_frames, n_features))
    for g in range(n_gestures):
        freq = rng.uniform(0.5, 2.0, size=n_features)
        phase = rng.uniform(0, 2 * np.pi, size=n_features)
        template = np.sin(2 * np.pi * freq * t[:, None] + phase)
        data[g] = template + 0.3 * rng.normal(size=(n_sequences, n_frames, n_features))
    return data


def _timed(call):
    start = time.perf_counter()
    result = call()
    return result, time.perf_counter() - start


def run_benchmark(n_iter: int = 10, n_gestures: int = 10, n_sequences: int = 50,
                  n_frames: int = 40, n_features: int = 3, n_states: int = 3,
                  n_mix: int = 3) -> dict:
    """All three measurements as a dict (seconds)."""
    try:
        from hmmlearn.hmm import GMMHMM
    except ImportError:
        raise ValueError("workbench bench compares against hmmlearn, a test dependency: "
                         "pip install -e '.[test]'") from None
    data = make_gesture_data(n_gestures, n_sequences, n_frames, n_features)
    starts = [GaussianMixtureHMM(n_states, n_mix, "full", n_iter=0).fit(gesture).get_parameters()
              for gesture in data]

    def ours():
        return [GaussianMixtureHMM.from_parameters(**p, n_iter=n_iter, tol=-np.inf,
                                                   covariance_centre="previous").fit(gesture)
                for p, gesture in zip(starts, data)]

    def reference():
        models = []
        for p, gesture in zip(starts, data):
            model = GMMHMM(n_components=n_states, n_mix=n_mix, covariance_type="full",
                           n_iter=n_iter, tol=-np.inf, init_params="", params="stmcw",
                           implementation="log")
            for name, value in p.items():
                setattr(model, name + "_", value.copy())
            model.fit(gesture.reshape(-1, n_features), [n_frames] * n_sequences)
            models.append(model)
        return models

    logger = logging.getLogger("hmmlearn")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        our_models, ours_s = _timed(ours)
        ref_models, ref_s = _timed(reference)
    finally:
        logger.setLevel(level)
    ours_final = float(sum(m.history_[-1] for m in our_models))
    ref_final = float(sum(m.monitor_.history[-1] for m in ref_models))

    from workbench.capture.simulated import GESTURES, simulate_gesture
    from workbench.recognition.recognizer import GestureRecognizer

    vocabulary = {g: [simulate_gesture(g, seed=1)] for g in GESTURES}
    # The first fit also pays one-off imports (scikit-learn's PCA, scipy's
    # splines): time three fits after it and keep the median.
    recognizer = GestureRecognizer().fit(vocabulary)
    train_s = float(np.median([_timed(lambda: GestureRecognizer().fit(vocabulary))[1]
                               for _ in range(3)]))
    probe = simulate_gesture(GESTURES[0], seed=5)
    recognizer.predict(probe)  # warm-up
    times = [_timed(lambda: recognizer.predict(probe))[1] for _ in range(30)]
    return {
        "shape": f"{n_gestures} gestures x {n_sequences} sequences x {n_frames} frames x "
                 f"{n_features} features, {n_states} states x {n_mix} mixtures, full, "
                 f"{n_iter} iterations",
        "ours_s": ours_s, "hmmlearn_s": ref_s, "ratio": ref_s / ours_s,
        "ours_final_loglik": ours_final, "hmmlearn_final_loglik": ref_final,
        "loglik_rel_diff": abs(ours_final - ref_final) / abs(ref_final),
        "vocabulary": f"{len(GESTURES)} simulated gestures, one sample each, config default",
        "train_vocabulary_s": train_s, "recognize_one_s": float(np.median(times)),
    }
