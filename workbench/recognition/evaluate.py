"""Measured accuracy of the recogniser, always beside the 1-NN DTW baseline.

Data sets and protocols
-----------------------
``ucr-wiimote`` (a folder ``gestures/wiimote-ucr`` of the data): the UCR archive's
AllGestureWiimoteX/Y/Z, one accelerometer axis per set, rows
``label<TAB>v1<TAB>v2...`` padded with NaN. Protocol A: train on the 300 TRAIN
rows, test on the 700 TEST rows (the published 1-NN DTW accuracies are 0.717
X, 0.730 Y, 0.651 Z). Protocol B, the paper's: the first TRAIN row of each
class (plus the recogniser's noise copies), test on TEST.

``uwave``: the uWave gesture library's raw layout, folders ``U<user> (<day>)``
holding ``*<gesture>-<repetition>.txt`` files of three columns x y z in g. Per
user: train on day 1, repetition 1 of each gesture; test on all the user's
other samples; per-user and mean accuracy.

``snr-sweep``: the paper's experiment, accuracy against the SNR of uniform
and Gaussian copies on the one-sample protocol, and the magnitude check (test
gestures scaled 0.5x to 2x).

``sample``: the bundled ``sample_data/gestures`` vocabulary (train/test split
of its ``vocabulary.json``).

Every report is a JSON-ready dict with at least ``accuracy``, ``dtw_accuracy``,
``per_class``, ``confusion`` and ``config``.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np

from workbench.recognition.dtw import DTWClassifier
from workbench.recognition.recognizer import CONFIGS, GestureRecognizer, gesture_array

__all__ = ["PUBLISHED_DTW", "load_ucr", "evaluate_ucr", "load_uwave", "evaluate_uwave",
           "snr_sweep", "evaluate_sample", "classification_report"]

PUBLISHED_DTW = {"X": 0.717, "Y": 0.730, "Z": 0.651}
UCR_CLASSES = {1: "pick-up", 2: "shake", 3: "right", 4: "left", 5: "up", 6: "down",
               7: "left circle", 8: "right circle", 9: "toward screen", 10: "away from screen"}
# DTW settings used everywhere: 64 frames (cubic spline), a 10 % band.
DTW_FRAMES, DTW_WINDOW = 64, 0.1


def classification_report(true, predicted, labels, dtw_predicted=None, *, rejected=None) -> dict:
    """accuracy, per_class (recall per label), confusion (rows true, columns
    predicted, in the order of ``labels``) and the same for DTW."""
    true = [str(x) for x in true]
    predicted = [str(x) for x in predicted]
    labels = [str(x) for x in labels]
    index = {label: i for i, label in enumerate(labels)}
    confusion = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for t, p in zip(true, predicted):
        confusion[index[t], index[p]] += 1
    totals = confusion.sum(axis=1)
    report = {
        "accuracy": float(np.mean([t == p for t, p in zip(true, predicted)])) if true else float("nan"),
        "per_class": {label: (float(confusion[i, i] / totals[i]) if totals[i] else None)
                      for i, label in enumerate(labels)},
        "confusion": confusion.tolist(), "labels": labels, "n_test": len(true),
    }
    if dtw_predicted is not None:
        dtw_predicted = [str(x) for x in dtw_predicted]
        report["dtw_accuracy"] = float(np.mean([t == p for t, p in zip(true, dtw_predicted)]))
        dtw_per_class = {}
        for label in labels:
            rows = [p == label for t, p in zip(true, dtw_predicted) if t == label]
            dtw_per_class[label] = float(np.mean(rows)) if rows else None
        report["dtw_per_class"] = dtw_per_class
    if rejected is not None:
        report["rejected"] = float(np.mean(rejected)) if len(rejected) else 0.0
    return report


def _config_summary(recognizer: GestureRecognizer) -> dict:
    return {"name": recognizer.config, **recognizer.settings,
            "dtw": {"n_frames": DTW_FRAMES, "window": DTW_WINDOW}}


def _fit_and_test(train: dict, tests: list, true: list, *, config="default", overrides=None,
                  dtw_train=None) -> dict:
    """Train the recogniser and DTW on ``train`` (label -> list of (n, d)),
    test on ``tests`` (list of (n, d)) with true labels."""
    recognizer = GestureRecognizer(config=config, **(overrides or {}))
    start = time.perf_counter()
    recognizer.fit(train)
    fit_s = time.perf_counter() - start
    start = time.perf_counter()
    predictions = recognizer.predict_many(tests)
    predict_s = time.perf_counter() - start
    dtw_train = train if dtw_train is None else dtw_train
    references = [x for label in sorted(dtw_train) for x in dtw_train[label]]
    reference_labels = [str(label) for label in sorted(dtw_train) for _ in dtw_train[label]]
    start = time.perf_counter()
    dtw = DTWClassifier(DTW_FRAMES, DTW_WINDOW).fit(references, reference_labels)
    dtw_predicted = dtw.predict(tests)
    dtw_s = time.perf_counter() - start
    report = classification_report(true, [p.best_label for p in predictions],
                                   sorted(recognizer.labels_, key=_natural), dtw_predicted,
                                   rejected=[not p.accepted for p in predictions])
    report["config"] = _config_summary(recognizer)
    report["n_train"] = sum(len(v) for v in train.values())
    report["seconds"] = {"fit": fit_s, "predict": predict_s, "dtw": dtw_s}
    report["_predicted"] = [p.best_label for p in predictions]
    report["_dtw_predicted"] = [str(p) for p in dtw_predicted]
    return report


def _public(report: dict) -> dict:
    """The report without the per-gesture prediction lists."""
    return {k: v for k, v in report.items() if not k.startswith("_")}


# ------------------------------------------------------------------ UCR
def load_ucr(path, axis: str, split: str) -> tuple[list[np.ndarray], list[str]]:
    """Rows of ``<path>/<axis>/<split>.tsv``: sequences (n_k, 1) without the
    NaN padding, and their labels as text ("1".."10")."""
    axis = str(axis).upper()
    if axis not in PUBLISHED_DTW:
        raise ValueError(f"axis must be X, Y or Z, got {axis!r}")
    file = Path(path) / axis / f"{split}.tsv"
    if not file.exists():
        raise FileNotFoundError(f"{file}: not found (give --path the wiimote-ucr folder that "
                                f"holds X/, Y/ and Z/ with TRAIN.tsv and TEST.tsv)")
    sequences, labels = [], []
    for number, line in enumerate(file.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        fields = line.split("\t")
        try:
            values = np.array([float(v) for v in fields], dtype=np.float64)
        except ValueError as error:
            raise ValueError(f"{file}, line {number}: {error}") from None
        if values.size < 2 or not np.isfinite(values[0]) or values[0] != int(values[0]):
            raise ValueError(f"{file}, line {number}: expected a class number then values")
        series = values[1:][np.isfinite(values[1:])]
        if series.size == 0:
            raise ValueError(f"{file}, line {number}: the row has no values")
        sequences.append(series[:, None])
        labels.append(str(int(values[0])))
    if not sequences:
        raise ValueError(f"{file}: no rows")
    return sequences, labels


def _group(sequences, labels) -> dict:
    grouped: dict[str, list] = {}
    for sequence, label in zip(sequences, labels):
        grouped.setdefault(label, []).append(sequence)
    return {label: grouped[label] for label in sorted(grouped, key=_natural)}


def _natural(label: str):
    return (0, int(label), "") if label.isdigit() else (1, 0, label)


def evaluate_ucr(path, axis: str, protocol: str = "A", *, config: str = "default",
                 overrides=None) -> dict:
    """Protocol A (all TRAIN rows) or B (the first TRAIN row of each class)."""
    protocol = str(protocol).upper()
    if protocol not in ("A", "B"):
        raise ValueError(f"protocol must be A or B, got {protocol!r}")
    train_x, train_y = load_ucr(path, axis, "TRAIN")
    test_x, test_y = load_ucr(path, axis, "TEST")
    train = _group(train_x, train_y)
    if protocol == "B":
        train = {label: items[:1] for label, items in train.items()}
    report = _public(_fit_and_test(train, test_x, test_y, config=config, overrides=overrides))
    report.update(dataset="ucr-wiimote", axis=str(axis).upper(), protocol=protocol,
                  published_dtw_accuracy=PUBLISHED_DTW[str(axis).upper()],
                  class_names={str(k): v for k, v in UCR_CLASSES.items()})
    return report


# ----------------------------------------------------------------- uWave
_UWAVE_FOLDER = re.compile(r"^U\s*(\d+)\s*\((\d+)\)$")
_UWAVE_FILE = re.compile(r"(\d+)-(\d+)\.txt$")


def load_uwave(folder) -> dict:
    """The uWave library's raw layout: ``{user: [(day, gesture, repetition, (n, 3)), ...]}``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such folder (give --path the uWave folder that "
                                f"holds 'U1 (1)', 'U1 (2)', ...)")
    users: dict[int, list] = {}
    for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
        match = _UWAVE_FOLDER.match(sub.name)
        if not match:
            continue
        user, day = int(match.group(1)), int(match.group(2))
        for file in sorted(sub.glob("*.txt")):
            name = _UWAVE_FILE.search(file.name)
            if not name:
                continue
            rows = []
            for number, line in enumerate(file.read_text(encoding="utf-8").splitlines(), start=1):
                if not line.strip():
                    continue
                parts = line.split()
                if len(parts) != 3:
                    raise ValueError(f"{file}, line {number}: expected 3 columns x y z, "
                                     f"got {len(parts)}")
                try:
                    rows.append([float(v) for v in parts])
                except ValueError as error:
                    raise ValueError(f"{file}, line {number}: {error}") from None
            if not rows:
                raise ValueError(f"{file}: no samples")
            users.setdefault(user, []).append(
                (day, int(name.group(1)), int(name.group(2)), np.array(rows)))
    if not users:
        raise ValueError(f"{folder}: no 'U<user> (<day>)' folders with '*<gesture>-<repetition>.txt' "
                         f"files: is this the uWave gesture library?")
    return dict(sorted(users.items()))


def evaluate_uwave(folder, *, config: str = "default", overrides=None) -> dict:
    """Per user: train on day 1 repetition 1 of each gesture, test on the rest."""
    users = load_uwave(folder)
    per_user, all_true, all_pred, all_dtw = {}, [], [], []
    for user, samples in users.items():
        # Day 1, repetition 1 of each gesture (the earliest one the folder has).
        train: dict[str, list] = {}
        tests = []
        for gesture in sorted({g for _, g, _, _ in samples}):
            own = sorted((day, rep, i) for i, (day, g, rep, _) in enumerate(samples) if g == gesture)
            train[str(gesture)] = [samples[own[0][2]][3]]
            tests += [(str(gesture), samples[i][3]) for _, _, i in own[1:]]
        if not tests:
            raise ValueError(f"{folder}: user {user} has no test samples besides the training ones")
        report = _fit_and_test(train, [d for _, d in tests], [label for label, _ in tests],
                               config=config, overrides=overrides)
        per_user[str(user)] = {"accuracy": report["accuracy"], "dtw_accuracy": report["dtw_accuracy"],
                               "n_test": report["n_test"]}
        all_true += [label for label, _ in tests]
        all_pred += report["_predicted"]
        all_dtw += report["_dtw_predicted"]
        config_summary = report["config"]
    labels = sorted(set(all_true) | set(all_pred), key=_natural)
    summary = classification_report(all_true, all_pred, labels, all_dtw)
    summary.update(dataset="uwave", per_user=per_user, config=config_summary,
                   pooled_accuracy=summary["accuracy"], pooled_dtw_accuracy=summary["dtw_accuracy"],
                   accuracy=float(np.mean([u["accuracy"] for u in per_user.values()])),
                   dtw_accuracy=float(np.mean([u["dtw_accuracy"] for u in per_user.values()])))
    return summary


# ------------------------------------------------------------- SNR sweep
def _simulated_vocabulary(seed_train=1, test_seeds=range(20, 25), size=1.0):
    from workbench.capture.simulated import GESTURES, simulate_gesture

    train = {g: [gesture_array(simulate_gesture(g, seed=seed_train))] for g in GESTURES}
    tests = [(g, gesture_array(simulate_gesture(g, seed=s, size=size)))
             for g in GESTURES for s in test_seeds]
    return train, tests


def snr_sweep(*, source: str = "simulated", path=None, axis: str = "X",
              snrs=(1, 2, 3, 4, 5, 6, 8, 10), kinds=("gaussian", "uniform"),
              scales=(0.5, 0.75, 1.0, 1.5, 2.0), config: str = "paper", overrides=None) -> dict:
    """Accuracy against SNR on the one-sample protocol, and against the
    magnitude of the test gestures (scaled about their mean)."""
    if source == "simulated":
        train, tests = _simulated_vocabulary()
    elif source == "ucr-wiimote":
        if path is None:
            raise ValueError("snr-sweep --source ucr-wiimote needs --path")
        train_x, train_y = load_ucr(path, axis, "TRAIN")
        test_x, test_y = load_ucr(path, axis, "TEST")
        train = {label: items[:1] for label, items in _group(train_x, train_y).items()}
        tests = list(zip(test_y, test_x))
    else:
        raise ValueError(f"source must be 'simulated' or 'ucr-wiimote', got {source!r}")
    true = [label for label, _ in tests]
    gestures = [data for _, data in tests]
    sweep = []
    for kind in kinds:
        for snr in snrs:
            options = dict(overrides or {}, snr=float(snr), noise=kind)
            report = _fit_and_test(train, gestures, true, config=config, overrides=options)
            sweep.append({"noise": kind, "snr": float(snr), "accuracy": report["accuracy"],
                          "dtw_accuracy": report["dtw_accuracy"]})
    best = max(sweep, key=lambda row: row["accuracy"])
    magnitude = []
    for scale in scales:
        scaled = [data.mean(axis=0) + float(scale) * (data - data.mean(axis=0)) for data in gestures]
        options = dict(overrides or {}, snr=best["snr"], noise=best["noise"])
        report = _fit_and_test(train, scaled, true, config=config, overrides=options)
        magnitude.append({"scale": float(scale), "accuracy": report["accuracy"],
                          "dtw_accuracy": report["dtw_accuracy"]})
    final = _fit_and_test(train, gestures, true, config=config,
                          overrides=dict(overrides or {}, snr=best["snr"], noise=best["noise"]))
    final = _public(final)
    final.update(dataset=f"snr-sweep/{source}", sweep=sweep, best=best, magnitude=magnitude)
    return final


# ---------------------------------------------------------------- sample
def evaluate_sample(folder, *, config: str = "default", overrides=None) -> dict:
    """Train on the vocabulary's train split, test on its test split."""
    from workbench.capture.io import load_vocabulary

    train_vocabulary = load_vocabulary(folder, split="train")
    test_vocabulary = load_vocabulary(folder, split="test")
    train = {label: [gesture_array(r) for r in items] for label, items in train_vocabulary.items()}
    tests = [(label, gesture_array(r)) for label, items in test_vocabulary.items() for r in items]
    report = _public(_fit_and_test(train, [d for _, d in tests], [label for label, _ in tests],
                                   config=config, overrides=overrides))
    report.update(dataset="sample", folder=str(folder))
    return report


def available_configs() -> list[str]:
    return sorted(CONFIGS)
