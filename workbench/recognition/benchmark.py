"""Speed measurements behind ``workbench bench``.

1. Baum-Welch here against hmmlearn's GMMHMM in both of its implementations
   ("log" and "scaling"), on the same data, in the same process, from the
   same initial parameters, for the same number of iterations (no early
   stop), in two cases: one model (50 sequences x 40 frames x 3 features,
   3 states x 3 full-covariance mixtures) and a 10-gesture vocabulary of such
   models. The three are run in turn ``runs`` times (the order rotating each
   round, so a burst of load on the machine hits all of them), and the
   medians and the ratios hmmlearn / ours are reported. All compute the same
   updates (``covariance_center="previous"`` is hmmlearn's), so the final
   log-likelihoods are reported too and must agree. BLAS is held to
   ``threads`` threads for all three (the arrays are small; on a shared
   machine extra BLAS threads only contend).
2. Training the default recogniser on a 10-gesture one-sample vocabulary
   (target < 0.5 s; median of ``runs`` fits, at least 3, after a first one
   that pays the one-off imports), against hmmlearn's GaussianHMM training
   the same models (same feature sequences and copies, made by the
   workbench, same starting parameters, iteration limit and variance floor).
3. Recognising one gesture (target < 2 ms: resample + features + every
   gesture's Forward pass + the rejection check), median of 30 after a
   warm-up, against the same features scored by the hmmlearn models (their
   ``score``, which sums over every final state).
   Both report wall-clock and processor-time medians and the ratios
   hmmlearn / ours of each, the runs of the two interleaved.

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
                                                     covariance_center="previous").fit(gesture)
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


def _reference_recognizer(recognizer, vocabulary):
    """The default recipe's HMMs trained by hmmlearn instead: the same feature
    sequences (each gesture's sample and its copies, made by the workbench),
    the same starting parameters (the left-right chain with skips, the
    workbench's initial means and variances), the same iteration limit,
    tolerance and variance floor. Returns (pipeline, list of hmmlearn models)."""
    from hmmlearn.hmm import GaussianHMM

    from workbench.recognition.recognizer import GestureRecognizer

    fitted = GestureRecognizer(n_iter=0).fit(vocabulary)   # the starting parameters
    models = []
    for label in fitted.labels_:
        sample = fitted.samples_[label][0]
        own = list(fitted.pipeline.transform([sample]))
        seed = int(fitted.random_state) + 1000 * fitted.labels_.index(label)
        sequences = own + fitted._copies(sample, seed * 7919)
        start = fitted.templates_[label][0]
        model = GaussianHMM(n_components=start.n_states, covariance_type="diag",
                            n_iter=int(recognizer.n_iter), tol=float(recognizer.tol),
                            min_covar=float(recognizer.min_covar), init_params="",
                            params="stmc", implementation="scaling")
        model.startprob_ = start.startprob_.copy()
        model.transmat_ = start.transmat_.copy()
        model.means_ = start.means_[:, 0, :].copy()
        model.covars_ = start.covars_[:, 0, :].copy()
        model.fit(np.concatenate(sequences), [len(x) for x in sequences])
        models.append(model)
    return fitted.pipeline, models


def _recognizer_speed(runs) -> dict:
    """Training the default recogniser on a 10-gesture vocabulary and
    recognising one gesture, against the same work done with hmmlearn's
    GaussianHMM (features and copies made by the workbench in both), in
    interleaved runs; wall-clock and processor-time medians."""
    from workbench.capture.simulated import GESTURES, simulate_gesture
    from workbench.recognition.recognizer import GestureRecognizer, gesture_array

    vocabulary = {g: [simulate_gesture(g, seed=1)] for g in GESTURES}
    # The first fits also pay one-off imports (scikit-learn's PCA, scipy's
    # splines): time the fits after them and keep the medians.
    recognizer = GestureRecognizer().fit(vocabulary)
    pipeline, reference = _reference_recognizer(recognizer, vocabulary)
    probe = simulate_gesture(GESTURES[0], seed=5)

    def reference_predict():
        features = pipeline.transform([recognizer._prepare(gesture_array(probe))])[0]
        return int(np.argmax([model.score(features) for model in reference]))

    calls = {"train": (lambda: GestureRecognizer().fit(vocabulary),
                       lambda: _reference_recognizer(recognizer, vocabulary)),
             "recognize": (lambda: recognizer.predict(probe), reference_predict)}
    repeats = {"train": max(int(runs), 3), "recognize": 30}
    out = {"vocabulary": f"{len(GESTURES)} simulated gestures, one sample each, config default"}
    for what, (ours, theirs) in calls.items():
        ours(), theirs()                                              # warm-up
        times = {"ours": [], "hmmlearn": []}
        cpu = {"ours": [], "hmmlearn": []}
        for run in range(repeats[what]):
            for name, call in (("ours", ours), ("hmmlearn", theirs))[::1 if run % 2 else -1]:
                processor = time.process_time()
                _, seconds = _timed(call)
                cpu[name].append(time.process_time() - processor)
                times[name].append(seconds)
        medians = {name: float(np.median(v)) for name, v in times.items()}
        cpu_medians = {name: float(np.median(v)) for name, v in cpu.items()}
        key = "train_vocabulary" if what == "train" else "recognize_one"
        out[f"{key}_s"] = medians["ours"]
        out[f"{key}_cpu_s"] = cpu_medians["ours"]
        out[f"{key}_hmmlearn_s"] = medians["hmmlearn"]
        out[f"{key}_hmmlearn_cpu_s"] = cpu_medians["hmmlearn"]
        out[f"{key}_ratio"] = medians["hmmlearn"] / medians["ours"]
        out[f"{key}_cpu_ratio"] = cpu_medians["hmmlearn"] / max(cpu_medians["ours"], 1e-9)
    out["targets_s"] = {"train_vocabulary": 0.5, "recognize_one": 0.002}
    return out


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
