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

``personal``: one person's recordings in the project's format, a folder of
``<label>/*.csv`` (the order of the file names is the order they were
performed: ``s<session>_r<repetition>.csv`` names give the sessions). Every
choice of k training performances per gesture in turn (a rotation: the r-th
performance of every gesture, or the k from the r-th on), tested on the rest;
mean, spread and worst rotation. Rejection: each gesture left out of training
in turn, the share of its performances rejected and the share of the known
gestures' performances wrongly rejected. ``--adapt``: the first performance
trains, the others come in the order performed, each scored and then given to
:meth:`GestureRecognizer.adapt` with its true label; accuracy per session.
``simulated-people``: the same protocol on people simulated by
:class:`workbench.capture.simulated.PersonModel` (several sessions each).

``snr-sweep``: the paper's experiment, accuracy against the SNR of uniform
and Gaussian copies on the one-sample protocol, and the magnitude check (test
gestures scaled 0.5x to 2x).

``sample``: the bundled ``sample_data/gestures`` vocabulary (train/test split
of its ``vocabulary.json``).

Every report is a JSON-ready dict with at least ``accuracy`` (the best label,
rejection ignored), ``accepted_accuracy`` (accepted and right: what the user
sees), ``rejected``, ``dtw_accuracy`` and ``config``; DTW is measured in
several variants (``dtw``: resampled to 64 frames with a 10 % band, and on the
raw series with a 10 % band or none) and ``dtw_accuracy`` is the strongest of
them on that data.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np

from workbench.recognition.dtw import DTWClassifier, RawDTWClassifier
from workbench.recognition.recognizer import (RECIPES, UNKNOWN, GestureRecognizer, gesture_array,
                                              trim_still_ends)

__all__ = ["PUBLISHED_DTW", "load_ucr", "evaluate_ucr", "load_uwave", "evaluate_uwave",
           "load_personal", "evaluate_personal", "simulated_people", "write_people",
           "evaluate_people", "snr_sweep", "evaluate_sample", "classification_report",
           "DTW_VARIANTS"]

PUBLISHED_DTW = {"X": 0.717, "Y": 0.730, "Z": 0.651}
UCR_CLASSES = {1: "pick-up", 2: "shake", 3: "right", 4: "left", 5: "up", 6: "down",
               7: "left circle", 8: "right circle", 9: "toward screen", 10: "away from screen"}
# DTW settings used everywhere: 64 frames (cubic spline), a 10 % band.
DTW_FRAMES, DTW_WINDOW = 64, 0.1
# The DTW baselines measured beside the recogniser; the strongest one on the
# data at hand is the one to beat.
DTW_VARIANTS = {
    "resampled-64-band-0.1": lambda: DTWClassifier(DTW_FRAMES, DTW_WINDOW),
    "raw-band-0.1": lambda: RawDTWClassifier(0.1),
    "raw-no-band": lambda: RawDTWClassifier(None),
    # the recogniser's cut of the still ends, given to DTW too
    "trimmed-raw-no-band": lambda: RawDTWClassifier(None, prepare=trim_still_ends),
}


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
    return {"name": recognizer.recipe, **recognizer.get_params(),
            "dtw": {name: name for name in DTW_VARIANTS}}


def make_recognizer(recipe: str = "default", params=None) -> GestureRecognizer:
    """The recogniser an evaluation trains: a recipe with parameters overridden."""
    return GestureRecognizer.from_recipe(recipe, **(params or {}))


def dtw_predictions(train: dict, tests: list, variants=None) -> dict:
    """label predictions of every DTW variant: name -> list of str."""
    references = [x for label in sorted(train) for x in train[label]]
    reference_labels = [str(label) for label in sorted(train) for _ in train[label]]
    out = {}
    for name in (DTW_VARIANTS if variants is None else variants):
        classifier = DTW_VARIANTS[name]().fit(references, reference_labels)
        out[name] = [str(p) for p in classifier.predict(tests)]
    return out


def _accuracy(true, predicted) -> float:
    return float(np.mean([t == p for t, p in zip(true, predicted)])) if len(true) else float("nan")


def _fit_and_test(train: dict, tests: list, true: list, *, recipe="default", params=None,
                  dtw_train=None, dtw_variants=None) -> dict:
    """Train the recogniser and DTW on ``train`` (label -> list of (n, d)),
    test on ``tests`` (list of (n, d)) with true labels."""
    recognizer = make_recognizer(recipe, params)
    start = time.perf_counter()
    recognizer.fit(train)
    fit_s = time.perf_counter() - start
    start = time.perf_counter()
    predictions = recognizer.predict_many(tests)
    predict_s = time.perf_counter() - start
    start = time.perf_counter()
    dtw = dtw_predictions(train if dtw_train is None else dtw_train, tests, dtw_variants)
    dtw_s = time.perf_counter() - start
    dtw_accuracies = {name: _accuracy(true, predicted) for name, predicted in dtw.items()}
    strongest = max(dtw_accuracies, key=dtw_accuracies.get)
    report = classification_report(true, [p.best_label for p in predictions],
                                   sorted(recognizer.labels_, key=_natural), dtw[strongest],
                                   rejected=[not p.accepted for p in predictions])
    report["accepted_accuracy"] = _accuracy(true, [p.label for p in predictions])
    report["dtw"] = dtw_accuracies
    report["dtw_strongest"] = strongest
    report["config"] = _config_summary(recognizer)
    report["n_train"] = sum(len(v) for v in train.values())
    report["seconds"] = {"fit": fit_s, "predict": predict_s, "dtw": dtw_s}
    report["_predicted"] = [p.best_label for p in predictions]
    report["_labels"] = [p.label for p in predictions]
    report["_dtw_predicted"] = dtw[strongest]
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


def _summary(values) -> dict:
    values = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    if values.size == 0:
        return {"mean": float("nan"), "std": float("nan"), "min": float("nan"), "max": float("nan")}
    return {"mean": float(values.mean()), "std": float(values.std()), "min": float(values.min()),
            "max": float(values.max())}


def _rotated(train_sets, tests_for, *, recipe, params, dtw_variants=None) -> dict:
    """Fit and test once per training set; ``tests_for(index)`` gives (tests, true)."""
    runs = []
    for index, train in enumerate(train_sets):
        tests, true = tests_for(index)
        report = _fit_and_test(train, tests, true, recipe=recipe, params=params,
                               dtw_variants=dtw_variants)
        runs.append(report)
    names = list(runs[0]["dtw"])
    dtw = {name: _summary([r["dtw"][name] for r in runs]) for name in names}
    strongest = max(dtw, key=lambda name: dtw[name]["mean"])
    return {
        "rotations": len(runs),
        "accuracy": float(np.mean([r["accuracy"] for r in runs])),
        "accepted_accuracy": float(np.mean([r["accepted_accuracy"] for r in runs])),
        "rejected": float(np.mean([r["rejected"] for r in runs])),
        "dtw_accuracy": dtw[strongest]["mean"], "dtw_strongest": strongest, "dtw": dtw,
        "accuracy_spread": _summary([r["accuracy"] for r in runs]),
        "accepted_accuracy_spread": _summary([r["accepted_accuracy"] for r in runs]),
        "per_rotation": [{"accuracy": r["accuracy"], "accepted_accuracy": r["accepted_accuracy"],
                          "rejected": r["rejected"], "dtw": r["dtw"]} for r in runs],
        "config": runs[0]["config"], "n_train": runs[0]["n_train"], "n_test": runs[0]["n_test"],
        "seconds": {key: float(np.mean([r["seconds"][key] for r in runs]))
                    for key in runs[0]["seconds"]},
    }


def evaluate_ucr(path, axis: str, protocol: str = "A", *, recipe: str = "default",
                 params=None, rotations: int | None = None, dtw_variants=None) -> dict:
    """Protocol A (all TRAIN rows) or B (one TRAIN row of each class, each row
    of the class in turn: the r-th row of every class trains rotation r;
    ``rotations`` evenly spaced ones when given, all of them otherwise)."""
    protocol = str(protocol).upper()
    if protocol not in ("A", "B"):
        raise ValueError(f"protocol must be A or B, got {protocol!r}")
    train_x, train_y = load_ucr(path, axis, "TRAIN")
    test_x, test_y = load_ucr(path, axis, "TEST")
    train = _group(train_x, train_y)
    if protocol == "A":
        report = _public(_fit_and_test(train, test_x, test_y, recipe=recipe, params=params,
                                       dtw_variants=dtw_variants))
    else:
        count = min(len(items) for items in train.values())
        choices = _choose(count, rotations)
        sets = [{label: [items[r]] for label, items in train.items()} for r in choices]
        report = _rotated(sets, lambda index: (test_x, test_y), recipe=recipe, params=params,
                          dtw_variants=dtw_variants)
        report["rows"] = choices
    report.update(dataset="ucr-wiimote", axis=str(axis).upper(), protocol=protocol,
                  published_dtw_accuracy=PUBLISHED_DTW[str(axis).upper()],
                  class_names={str(k): v for k, v in UCR_CLASSES.items()})
    return report


def _choose(count: int, rotations: int | None) -> list[int]:
    """Every index below ``count``, or ``rotations`` of them evenly spaced."""
    if rotations is None or int(rotations) >= count:
        return list(range(count))
    if int(rotations) < 1:
        raise ValueError(f"rotations must be >= 1, got {rotations}")
    return sorted({int(i) for i in np.linspace(0, count - 1, int(rotations)).round()})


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


def _adapt_run(train: dict, stream: list, *, recipe, params, dtw_keep: int = 10) -> dict:
    """Learning from use: train on ``train`` (label -> [(n, d)]), then for each
    (session, label, (n, d)) of ``stream`` in order: recognise, then adapt with
    the true label. The resampled DTW gets the same adaptation (each
    performance joins its gesture's references, the ``dtw_keep`` most recent
    kept beside the training ones). Accuracy per session."""
    recognizer = make_recognizer(recipe, params).fit(train)
    references = {label: list(items) for label, items in train.items()}
    trained = {label: len(items) for label, items in train.items()}
    rows = []
    for session, label, data in stream:
        prediction = recognizer.predict(data)
        classifier = DTW_VARIANTS["resampled-64-band-0.1"]().fit(
            [x for key in sorted(references) for x in references[key]],
            [key for key in sorted(references) for _ in references[key]])
        rows.append((session, label, prediction.best_label, prediction.label,
                     str(classifier.predict([data])[0])))
        recognizer.adapt(data, label)
        references[label].append(data)
        if len(references[label]) > trained[label] + dtw_keep:
            del references[label][trained[label]]
    per_session = {}
    for session in sorted({row[0] for row in rows}, key=_natural_any):
        part = [row for row in rows if row[0] == session]
        per_session[str(session)] = {
            "accuracy": _accuracy([r[1] for r in part], [r[2] for r in part]),
            "accepted_accuracy": _accuracy([r[1] for r in part], [r[3] for r in part]),
            "dtw_accuracy": _accuracy([r[1] for r in part], [r[4] for r in part]),
            "n_test": len(part)}
    return {"accuracy": _accuracy([r[1] for r in rows], [r[2] for r in rows]),
            "accepted_accuracy": _accuracy([r[1] for r in rows], [r[3] for r in rows]),
            "dtw_accuracy": _accuracy([r[1] for r in rows], [r[4] for r in rows]),
            "per_session": per_session, "n_test": len(rows),
            "templates": {label: len(models) for label, models in recognizer.templates_.items()}}


def _natural_any(value):
    return _natural(str(value))


def evaluate_uwave(folder, *, recipe: str = "default", params=None, adapt: bool = False,
                   dtw_variants=None) -> dict:
    """Per user: train on day 1 repetition 1 of each gesture, test on the rest
    (with ``adapt``: in the order performed, each adapted after it is scored)."""
    users = load_uwave(folder)
    per_user = {}
    pooled_true, pooled_predicted = [], []
    for user, samples in users.items():
        # Day 1, repetition 1 of each gesture (the earliest one the folder has).
        train: dict[str, list] = {}
        tests = []
        for gesture in sorted({g for _, g, _, _ in samples}):
            own = sorted((day, rep, i) for i, (day, g, rep, _) in enumerate(samples) if g == gesture)
            train[str(gesture)] = [samples[own[0][2]][3]]
            tests += [(day, rep, str(gesture), samples[i][3]) for day, rep, i in own[1:]]
        if not tests:
            raise ValueError(f"{folder}: user {user} has no test samples besides the training ones")
        if adapt:
            stream = [(day, label, data) for day, rep, label, data in
                      sorted(tests, key=lambda row: (row[0], row[1], _natural(row[2])))]
            per_user[str(user)] = _adapt_run(train, stream, recipe=recipe, params=params)
            continue
        report = _fit_and_test(train, [row[3] for row in tests], [row[2] for row in tests],
                               recipe=recipe, params=params, dtw_variants=dtw_variants)
        per_user[str(user)] = {key: report[key] for key in
                               ("accuracy", "accepted_accuracy", "rejected", "dtw_accuracy",
                                "dtw", "n_test")}
        pooled_true += [row[2] for row in tests]
        pooled_predicted += report["_predicted"]
    accuracies = [u["accuracy"] for u in per_user.values()]
    summary = {"dataset": "uwave", "adapt": bool(adapt), "per_user": per_user,
               "accuracy": float(np.mean(accuracies)), "worst_user": float(np.min(accuracies)),
               "accepted_accuracy": float(np.mean([u["accepted_accuracy"]
                                                   for u in per_user.values()])),
               "dtw_accuracy": float(np.mean([u["dtw_accuracy"] for u in per_user.values()])),
               "config": _config_summary(make_recognizer(recipe, params))}
    if not adapt:
        labels = sorted(set(pooled_true) | set(pooled_predicted), key=_natural)
        pooled = classification_report(pooled_true, pooled_predicted, labels)
        summary.update(per_class=pooled["per_class"], confusion=pooled["confusion"],
                       labels=labels, pooled_accuracy=pooled["accuracy"])
        summary["rejected"] = float(np.mean([u["rejected"] for u in per_user.values()]))
        summary["dtw"] = {name: float(np.mean([u["dtw"][name] for u in per_user.values()]))
                          for name in next(iter(per_user.values()))["dtw"]}
    return summary


# -------------------------------------------------------------- personal
_SESSION_NAME = re.compile(r"^s(\d+)_r(\d+)$")


def load_personal(folder) -> dict:
    """One person's recordings: ``{label: [(session, Recording), ...]}`` in the
    order performed (file names sorted naturally; ``s<session>_r<rep>`` names
    give the session, other names count as session 1)."""
    from workbench.capture.io import load_recording

    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such folder (give --path a folder of one person's "
                                f"recordings, one subfolder per gesture: <label>/*.csv)")
    gestures = {}
    for sub in sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")):
        files = sorted(sub.glob("*.csv"), key=lambda f: _natural_name(f.stem))
        if not files:
            continue
        items = []
        for file in files:
            recording = load_recording(file)
            match = _SESSION_NAME.match(file.stem)
            session = int(match.group(1)) if match else int(recording.metadata.get("session", 1))
            items.append((session, recording.with_label(sub.name)))
        gestures[sub.name] = items
    if not gestures:
        raise ValueError(f"{folder}: no <label>/*.csv recordings (one subfolder per gesture, "
                         f"named after it, holding that gesture's .csv recordings)")
    if len(gestures) < 2:
        raise ValueError(f"{folder}: only one gesture ({next(iter(gestures))}); recognition "
                         f"needs at least two")
    short = [label for label, items in gestures.items() if len(items) < 2]
    if short:
        raise ValueError(f"{folder}: gesture(s) {', '.join(short)} have one recording; every "
                         f"gesture needs one to train on and at least one to test")
    return gestures


def _natural_name(name: str):
    return [(0, int(part), "") if part.isdigit() else (1, 0, part)
            for part in re.split(r"(\d+)", name)]


def evaluate_personal(source, *, k: int = 1, recipe: str = "default", params=None,
                      rotations: int | None = None, rejection: bool = True,
                      rejection_rotations: int | None = 3, adapt: bool = False,
                      dtw_variants=None) -> dict:
    """The per-person protocol on a folder (see :func:`load_personal`) or on
    ``{label: [(session, Recording or (n, d)), ...]}`` in the order performed.

    Rotation r trains on performances r .. r + k - 1 (modulo the gesture's
    count) of every gesture and tests on all the others; every r below the
    smallest count, or ``rotations`` of them evenly spaced. Rejection (each
    gesture left out of training in turn) runs on ``rejection_rotations`` of
    those rotations (None: all). ``adapt`` replaces the rotations by the
    learning-from-use run (the first k performances train)."""
    gestures = load_personal(source) if not isinstance(source, dict) else source
    data = {str(label): [(session, gesture_array(item)) for session, item in items]
            for label, items in gestures.items()}
    k = int(k)
    smallest = min(len(items) for items in data.values())
    if not 1 <= k < smallest:
        raise ValueError(f"k must be between 1 and {smallest - 1} (the fewest performances of a "
                         f"gesture minus one), got {k}")
    labels = sorted(data)
    report = {"dataset": "personal", "k": k, "gestures": labels,
              "performances": {label: len(items) for label, items in data.items()}}
    if adapt:
        train = {label: [x for _, x in data[label][:k]] for label in labels}
        order = sorted(((session, index, label, x) for label in labels
                        for index, (session, x) in enumerate(data[label][k:])),
                       key=lambda row: (row[0], row[1], row[2]))
        run = _adapt_run(train, [(s_, label, x) for s_, _, label, x in order],
                         recipe=recipe, params=params)
        report.update(run, adapt=True, config=_config_summary(make_recognizer(recipe, params)))
        return report

    choices = _choose(smallest, rotations)

    def split(r):
        train, tests, true = {}, [], []
        for label in labels:
            items = data[label]
            chosen = {(r + j) % len(items) for j in range(k)}
            train[label] = [items[i][1] for i in sorted(chosen)]
            tests += [items[i][1] for i in range(len(items)) if i not in chosen]
            true += [label] * (len(items) - len(chosen))
        return train, tests, true

    splits = [split(r) for r in choices]
    report.update(_rotated([s_[0] for s_ in splits], lambda i: (splits[i][1], splits[i][2]),
                           recipe=recipe, params=params, dtw_variants=dtw_variants))
    report["training_performances"] = choices
    if rejection:
        report["rejection"] = _leave_one_out(splits, _choose(len(splits), rejection_rotations)
                                             if rejection_rotations is not None
                                             else list(range(len(splits))),
                                             recipe=recipe, params=params)
    return report


def _leave_one_out(splits, which, *, recipe, params) -> dict:
    """Each gesture left out of training in turn: how often its performances
    are rejected (should be always) and the known ones wrongly rejected."""
    left_out_rejected, known_rejected, known_right = [], [], []
    for index in which:
        train, tests, true = splits[index]
        for label in sorted(train):
            if len(train) < 3:
                break
            partial = {key: value for key, value in train.items() if key != label}
            recognizer = make_recognizer(recipe, params).fit(partial)
            predictions = recognizer.predict_many(tests)
            outside = [p for p, t in zip(predictions, true) if t == label] + \
                recognizer.predict_many(train[label])
            inside = [(p, t) for p, t in zip(predictions, true) if t != label]
            left_out_rejected.append(np.mean([p.label == UNKNOWN for p in outside]))
            known_rejected.append(np.mean([p.label == UNKNOWN for p, _ in inside]))
            known_right.append(np.mean([p.label == t for p, t in inside]))
    if not left_out_rejected:
        return {"note": "needs at least three gestures"}
    return {"left_out_rejected": float(np.mean(left_out_rejected)),
            "known_rejected": float(np.mean(known_rejected)),
            "known_accepted_accuracy": float(np.mean(known_right)),
            "runs": len(left_out_rejected), "rotations": list(which)}


def simulated_people(people=range(1, 9), *, gestures=None, sessions: int = 7,
                     repetitions: int = 10) -> dict:
    """``{person: {label: [(session, Recording), ...]}}`` from the simulated
    person model, in the order performed."""
    from workbench.capture.simulated import GESTURES, person_sessions

    gestures = GESTURES if gestures is None else tuple(gestures)
    return {int(person): {label: [(session, recording) for session, _, recording in items]
                          for label, items in person_sessions(int(person), gestures, sessions,
                                                              repetitions).items()}
            for person in people}


def write_people(folder, people=range(1, 9), *, gestures=None, sessions: int = 7,
                 repetitions: int = 10) -> list[Path]:
    """Write simulated people as ``<folder>/person<i>/<label>/s<session>_r<rep>.csv``
    (each person's folder is what ``evaluate personal --path`` reads)."""
    from workbench.capture.io import save_recording
    from workbench.capture.simulated import GESTURES, person_sessions

    gestures = GESTURES if gestures is None else tuple(gestures)
    written = []
    for person in people:
        for label, items in person_sessions(int(person), gestures, sessions, repetitions).items():
            for session, repetition, recording in items:
                path = Path(folder) / f"person{int(person)}" / label / \
                    f"s{session:02d}_r{repetition:02d}.csv"
                written.append(save_recording(recording, path))
    return written


def evaluate_people(source, **options) -> dict:
    """:func:`evaluate_personal` for every person: ``source`` is a folder of
    person folders or ``{person: gestures}``; mean over people and the worst."""
    if isinstance(source, dict):
        people = source
    else:
        folder = Path(source)
        if not folder.is_dir():
            raise FileNotFoundError(f"{folder}: no such folder of person folders")
        people = {p.name: p for p in sorted(folder.iterdir()) if p.is_dir()}
        if not people:
            raise ValueError(f"{folder}: no person folders (each holding <label>/*.csv)")
    per_person = {str(name): evaluate_personal(value, **options) for name, value in people.items()}
    keys = ["accuracy", "accepted_accuracy", "dtw_accuracy"]
    summary = {key: float(np.mean([r[key] for r in per_person.values()])) for key in keys}
    summary.update({f"worst_{key}": float(np.min([r[key] for r in per_person.values()]))
                    for key in keys})
    first = next(iter(per_person.values()))
    if "rejection" in first and "left_out_rejected" in first["rejection"]:
        summary["rejection"] = {key: float(np.mean([r["rejection"][key] for r in per_person.values()]))
                                for key in ("left_out_rejected", "known_rejected",
                                            "known_accepted_accuracy")}
    if "dtw" in first:
        summary["dtw"] = {name: float(np.mean([r["dtw"][name]["mean"] for r in per_person.values()]))
                          for name in first["dtw"]}
    summary.update(dataset="people", per_person={
        name: {key: r.get(key) for key in keys + ["accuracy_spread", "per_session"] if key in r}
        for name, r in per_person.items()}, config=first["config"])
    return summary


# ------------------------------------------------------------- SNR sweep
def _simulated_vocabulary(seed_train=1, test_seeds=range(20, 25), size=1.0):
    from workbench.capture.simulated import GESTURES, simulate_gesture

    train = {g: [gesture_array(simulate_gesture(g, seed=seed_train))] for g in GESTURES}
    tests = [(g, gesture_array(simulate_gesture(g, seed=s, size=size)))
             for g in GESTURES for s in test_seeds]
    return train, tests


def _people_splits(people=(1, 2, 3), sessions: int = 3, repetitions: int = 4,
                   rotations: int = 2) -> list:
    """(train, tests, true) of the one-sample per-person protocol on simulated
    people: for each person, ``rotations`` choices of the training performance."""
    splits = []
    for gestures in simulated_people(people, sessions=sessions, repetitions=repetitions).values():
        data = {label: [gesture_array(r) for _, r in items] for label, items in gestures.items()}
        count = min(len(items) for items in data.values())
        for r in _choose(count, rotations):
            train = {label: [items[r]] for label, items in data.items()}
            tests = [(label, x) for label, items in data.items()
                     for i, x in enumerate(items) if i != r]
            splits.append((train, tests))
    return splits


def snr_sweep(*, source: str = "people", path=None, axis: str = "X",
              snrs=(1, 2, 3, 4, 5, 6, 8, 10), kinds=("gaussian", "uniform"),
              scales=(0.5, 0.75, 1.0, 1.5, 2.0), recipe: str = "paper", params=None,
              people=(1, 2, 3)) -> dict:
    """Accuracy against SNR on the one-sample protocol, and against the
    magnitude of the test gestures (scaled about their mean). ``source``:
    "people" (the per-person protocol on simulated people, a few rotations
    each), "simulated" (one simulated performance per gesture, five more of
    other seeds) or "ucr-wiimote" (protocol B, the first TRAIN row)."""
    if source == "people":
        splits = _people_splits(tuple(people))
    elif source == "simulated":
        splits = [_simulated_vocabulary()]
    elif source == "ucr-wiimote":
        if path is None:
            raise ValueError("snr-sweep --source ucr-wiimote needs --path")
        train_x, train_y = load_ucr(path, axis, "TRAIN")
        test_x, test_y = load_ucr(path, axis, "TEST")
        train = {label: items[:1] for label, items in _group(train_x, train_y).items()}
        splits = [(train, list(zip(test_y, test_x)))]
    else:
        raise ValueError(f"source must be 'people', 'simulated' or 'ucr-wiimote', got {source!r}")

    def run(options, scale=1.0):
        rows = []
        for train, tests in splits:
            gestures = [x for _, x in tests]
            if scale != 1.0:
                gestures = [x.mean(axis=0) + float(scale) * (x - x.mean(axis=0)) for x in gestures]
            rows.append(_fit_and_test(train, gestures, [label for label, _ in tests],
                                      recipe=recipe, params=options,
                                      dtw_variants=["resampled-64-band-0.1"]))
        return {key: float(np.mean([r[key] for r in rows]))
                for key in ("accuracy", "accepted_accuracy", "dtw_accuracy")}

    sweep = []
    for kind in kinds:
        for snr in snrs:
            sweep.append({"noise": kind, "snr": float(snr),
                          **run(dict(params or {}, snr=float(snr), noise=kind))})
    best = max(sweep, key=lambda row: row["accuracy"])
    options = dict(params or {}, snr=best["snr"], noise=best["noise"])
    magnitude = [{"scale": float(scale), **run(options, scale)} for scale in scales]
    final = run(options)
    final.update(dataset=f"snr-sweep/{source}", sweep=sweep, best=best, magnitude=magnitude,
                 splits=len(splits), config=_config_summary(make_recognizer(recipe, options)))
    return final


# ---------------------------------------------------------------- sample
def evaluate_sample(folder, *, recipe: str = "default", params=None, dtw_variants=None) -> dict:
    """Train on the vocabulary's train split, test on its test split."""
    from workbench.capture.io import load_vocabulary

    train_vocabulary = load_vocabulary(folder, split="train")
    test_vocabulary = load_vocabulary(folder, split="test")
    train = {label: [gesture_array(r) for r in items] for label, items in train_vocabulary.items()}
    tests = [(label, gesture_array(r)) for label, items in test_vocabulary.items() for r in items]
    report = _public(_fit_and_test(train, [d for _, d in tests], [label for label, _ in tests],
                                   recipe=recipe, params=params, dtw_variants=dtw_variants))
    report.update(dataset="sample", folder=str(folder))
    return report


def available_recipes() -> list[str]:
    return sorted(RECIPES)
