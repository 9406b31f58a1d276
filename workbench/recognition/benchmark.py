"""Speed measurements behind ``workbench bench``.

1. Baum-Welch here against hmmlearn's GMMHMM in both of its implementations
   ("log" and "scaling"), on the same data, in the same process, from the
   same initial parameters, for the same number of iterations (no early
   stop), in two cases: one model (50 sequences x 40 frames x 3 features,
   3 states x 3 full-covariance mixtures) and a 10-gesture vocabulary of such
   models. The three are run in turn ``runs`` times (the order rotating each
   round, so a burst of load on the machine hits all of them), and the
   medians and the ratios hmmlearn / ours are reported. All compute the same
   updates (``covariance_centre="previous"`` is hmmlearn's), so the final
   log-likelihoods are reported too and must agree. BLAS is held to
   ``threads`` threads for all three (the arrays are small; on a shared
   machine extra BLAS threads only contend).
2. Training the default recogniser on a 10-gesture one-sample vocabulary
   (median of ``runs`` fits after a first one that pays the one-off imports).
3. Recognising one gesture (resample + features + every gesture's Forward
   pass), median of 30 after a warm-up.

hmmlearn and threadpoolctl are test dependencies: without them the command
says how to get them.
"""

from __future__ import annotations

import logging
import time
from contextlib import nullcontext

import numpy as np

from workbench.recognition.hmm import GaussianMixtureHMM

__all__ = ["CASES", "make_gesture_data", "run_benchmark"]

IMPLEMENTATIONS = ("ours", "hmmlearn_log", "hmmlearn_scaling")
# name -> number of gestures (each 50 sequences x 40 frames x 3 features).
CASES = {"single": 1, "vocabulary": 10}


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


def _trainers(data, starts, n_iter, n_states, n_mix):
    """implementation name -> a call training every gesture's model from its
    start; each call returns the total final log-likelihood."""
    from hmmlearn.hmm import GMMHMM

    n_sequences, n_frames, n_features = data.shape[1:]

    def ours():
        models = [GaussianMixtureHMM.from_parameters(**p, n_iter=n_iter, tol=-np.inf,
                                                     covariance_centre="previous").fit(gesture)
                  for p, gesture in zip(starts, data)]
        return float(sum(m.history_[-1] for m in models))

    def reference(implementation):
        def train():
            total = 0.0
            for p, gesture in zip(starts, data):
                model = GMMHMM(n_components=n_states, n_mix=n_mix, covariance_type="full",
                               n_iter=n_iter, tol=-np.inf, init_params="", params="stmcw",
                               implementation=implementation)
                for name, value in p.items():
                    setattr(model, name + "_", value.copy())
                model.fit(gesture.reshape(-1, n_features), [n_frames] * n_sequences)
                total += model.monitor_.history[-1]
            return float(total)
        return train

    return {"ours": ours, "hmmlearn_log": reference("log"),
            "hmmlearn_scaling": reference("scaling")}


def _baum_welch_case(n_gestures, n_iter, runs, n_sequences=50, n_frames=40, n_features=3,
                     n_states=3, n_mix=3) -> dict:
    data = make_gesture_data(n_gestures, n_sequences, n_frames, n_features)
    starts = [GaussianMixtureHMM(n_states, n_mix, "full", n_iter=0).fit(gesture).get_parameters()
              for gesture in data]
    trainers = _trainers(data, starts, n_iter, n_states, n_mix)
    times = {name: [] for name in IMPLEMENTATIONS}
    finals = {}
    for run in range(runs):
        order = IMPLEMENTATIONS[run % 3:] + IMPLEMENTATIONS[:run % 3]
        for name in order:
            finals[name], seconds = _timed(trainers[name])
            times[name].append(seconds)
    medians = {name: float(np.median(values)) for name, values in times.items()}
    return {
        "shape": f"{n_gestures} x {n_sequences} sequences x {n_frames} frames x {n_features} "
                 f"features, {n_states} states x {n_mix} full-covariance mixtures",
        "ours_s": medians["ours"], "hmmlearn_log_s": medians["hmmlearn_log"],
        "hmmlearn_scaling_s": medians["hmmlearn_scaling"],
        "ratio_log": medians["hmmlearn_log"] / medians["ours"],
        "ratio_scaling": medians["hmmlearn_scaling"] / medians["ours"],
        "runs_s": times,
        "final_loglik": finals,
        "loglik_rel_diff": max(abs(finals["ours"] - finals[name]) / abs(finals[name])
                               for name in ("hmmlearn_log", "hmmlearn_scaling")),
    }


def _recognizer_speed(runs) -> dict:
    from workbench.capture.simulated import GESTURES, simulate_gesture
    from workbench.recognition.recognizer import GestureRecognizer

    vocabulary = {g: [simulate_gesture(g, seed=1)] for g in GESTURES}
    # The first fit also pays one-off imports (scikit-learn's PCA, scipy's
    # splines): time the fits after it and keep the median.
    recognizer = GestureRecognizer().fit(vocabulary)
    train_s = float(np.median([_timed(lambda: GestureRecognizer().fit(vocabulary))[1]
                               for _ in range(runs)]))
    probe = simulate_gesture(GESTURES[0], seed=5)
    recognizer.predict(probe)  # warm-up
    times = [_timed(lambda: recognizer.predict(probe))[1] for _ in range(30)]
    return {"vocabulary": f"{len(GESTURES)} simulated gestures, one sample each, config default",
            "train_vocabulary_s": train_s, "recognize_one_s": float(np.median(times))}


def run_benchmark(n_iter: int = 20, runs: int = 5, cases=tuple(CASES), threads: int | None = 1,
                  recognizer: bool = True) -> dict:
    """Every measurement as one dict (seconds, ratios hmmlearn / ours).

    Parameters
    ----------
    n_iter : Baum-Welch iterations for every implementation.
    runs : interleaved runs per implementation (the medians are reported).
    cases : names from :data:`CASES`.
    threads : BLAS threads for the whole measurement; None leaves the libraries' default.
    recognizer : also time training the vocabulary and one recognition.
    """
    if n_iter < 1 or runs < 1:
        raise ValueError(f"iterations and runs must be >= 1, got {n_iter} and {runs}")
    unknown = [case for case in cases if case not in CASES]
    if unknown:
        raise ValueError(f"unknown benchmark case(s) {unknown}: choose from {sorted(CASES)}")
    try:
        import hmmlearn.hmm  # noqa: F401
        from threadpoolctl import threadpool_limits
    except ImportError:
        raise ValueError("workbench bench compares against hmmlearn, a test dependency: "
                         "pip install -e '.[test]'") from None
    logger = logging.getLogger("hmmlearn")
    level = logger.level
    logger.setLevel(logging.ERROR)
    report = {"iterations": int(n_iter), "runs": int(runs),
              "blas_threads": "library default" if threads is None else int(threads),
              "cases": {}}
    try:
        with threadpool_limits(threads) if threads is not None else nullcontext():
            for case in cases:
                report["cases"][case] = _baum_welch_case(CASES[case], n_iter, runs)
            if recognizer:
                report.update(_recognizer_speed(runs))
    finally:
        logger.setLevel(level)
    return report
