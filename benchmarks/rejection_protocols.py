"""Rejection of gestures outside the vocabulary, measured on every protocol
that has one person's repetitions: simulated people and the bundled
vocabulary (each gesture left out of training in turn; ``evaluate personal``'s
``rejection``), for one recogniser configuration.

    python benchmarks/rejection_protocols.py OUT.json [--people 1,2] [--recipe default] [--set KEY=VALUE ...]

``--set KEY=VALUE`` overrides a recogniser parameter (numbers are read as numbers), for
example ``threshold_rule=own rejection_slack=2.0`` (the previous default).
Simulated people: 3 sessions x 4 repetitions x 10 gestures, the first
performance of each gesture trains; the bundled vocabulary: every performance
in turn trains (5 rotations), rejection on 3 of them; the simulated remote
(what the app's Live step performs): the bundled vocabulary's train split
trains, ``simulate_gesture(label, seed=1000..1005)`` of every gesture test
(accepted, accepted and right), and each gesture left out of training in turn
(its six performances rejected).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.capture.io import load_vocabulary  # noqa: E402
from workbench.capture.simulated import simulate_gesture  # noqa: E402
from workbench.recognition import evaluate  # noqa: E402
from workbench.recognition.recognizer import UNKNOWN  # noqa: E402

SAMPLE = PROJECT_ROOT / "sample_data" / "gestures"
REMOTE_SEEDS = range(1000, 1006)


def simulated_remote(recipe: str, params: dict) -> dict:
    """The simulated remote's performances against the bundled vocabulary's train split."""
    train = {label: list(items) for label, items in load_vocabulary(SAMPLE, split="train").items()}
    tests = [(label, simulate_gesture(label, seed=seed)) for label in sorted(train)
             for seed in REMOTE_SEEDS]
    predictions = evaluate.make_recognizer(recipe, params).fit(train).predict_many(
        [x for _, x in tests])
    missed = [f"{label} {seed}" for (label, _), p, seed in
              zip(tests, predictions, list(REMOTE_SEEDS) * len(train)) if p.label != label]
    rejected = []
    for left_out in sorted(train):
        partial = {key: value for key, value in train.items() if key != left_out}
        outside = [x for label, x in tests if label == left_out]
        found = evaluate.make_recognizer(recipe, params).fit(partial).predict_many(outside)
        rejected.append(np.mean([p.label == UNKNOWN for p in found]))
    return {"accepted": float(np.mean([p.accepted for p in predictions])),
            "accepted_accuracy": float(np.mean([p.label == label
                                                for (label, _), p in zip(tests, predictions)])),
            "not_recognized": missed, "left_out_rejected": float(np.mean(rejected))}


def _value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return {"None": None, "True": True, "False": False}.get(text, text)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--people", default="1,2")
    parser.add_argument("--recipe", default="default")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    params = dict(item.split("=", 1) for item in args.overrides)
    params = {key: _value(value) for key, value in params.items()}
    report = {"recipe": args.recipe, "params": params}
    start = time.time()
    people = evaluate.simulated_people([int(p) for p in args.people.split(",")], sessions=3,
                                       repetitions=4)
    report["people"] = {str(person): evaluate.evaluate_personal(
        gestures, recipe=args.recipe, params=params, rotations=1, rejection_rotations=1,
        dtw_variants=["trimmed-raw-no-band"]) for person, gestures in people.items()}
    report["vocabulary"] = evaluate.evaluate_personal(SAMPLE, recipe=args.recipe, params=params,
                                                      dtw_variants=["trimmed-raw-no-band"])
    report["remote"] = simulated_remote(args.recipe, params)
    report["seconds"] = time.time() - start
    summary = {name: {key: r[key] for key in ("accuracy", "accepted_accuracy", "dtw_accuracy")}
               | r["rejection"] for name, r in
               [*(("person " + p, r) for p, r in report["people"].items()),
                ("vocabulary", report["vocabulary"])]}
    summary["simulated remote"] = report["remote"]
    report["summary"] = summary
    Path(args.out).write_text(json.dumps(report, indent=1), encoding="utf-8")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
