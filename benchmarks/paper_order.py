"""Why the paper's recipe falls short: a 3-state ergodic HMM cannot tell two
gestures apart that differ only in the order of their strokes.

Two gestures from one simulated person: "down, then left" and "left, then
down" (the two strokes of each performance joined in the two orders). One
performance of each trains the ``paper`` recipe and the default; every other
performance is recognised. Printed (JSON): accuracy of both recipes, the
Viterbi state path of one test performance of each gesture under both paper
models (run-length encoded), and the paper models' transition matrices.

    python benchmarks/paper_order.py [OUT.json]
"""

from __future__ import annotations

import json
import sys

import numpy as np

from workbench.capture.simulated import PersonModel
from workbench.recognition.recognizer import GestureRecognizer, gesture_array


def performances(person: int = 1, sessions: int = 3, repetitions: int = 4) -> dict:
    model = PersonModel(person)
    out = {"down, then left": [], "left, then down": []}
    for session in range(1, sessions + 1):
        for repetition in range(1, repetitions + 1):
            down = gesture_array(model.record("swipe_down", session, repetition))
            left = gesture_array(model.record("swipe_left", session, repetition))
            out["down, then left"].append(np.concatenate([down, left]))
            out["left, then down"].append(np.concatenate([left, down]))
    return out


def run_lengths(path) -> list:
    runs, start = [], 0
    for index in range(1, len(path) + 1):
        if index == len(path) or path[index] != path[start]:
            runs.append([int(path[start]), index - start])
            start = index
    return runs


def main(argv) -> dict:
    data = performances()
    train = {label: items[:1] for label, items in data.items()}
    tests = [(label, x) for label, items in data.items() for x in items[1:]]
    report = {"n_test": len(tests)}
    for recipe in ("paper", "default"):
        recognizer = GestureRecognizer.from_recipe(recipe).fit(train)
        predictions = recognizer.predict_many([x for _, x in tests])
        report[recipe] = {"accuracy": float(np.mean([p.best_label == label for (label, _), p
                                                      in zip(tests, predictions)]))}
        if recipe == "paper":
            paths = {}
            for label in data:
                features = recognizer.features([data[label][1]])[0]
                paths[label] = {model_label: run_lengths(model.decode(features)[1])
                                for model_label, model in recognizer.models.items()}
                # the same frames under both models: the log-likelihood gap per frame
                scores = {m: float(model.score(features)) / len(features)
                          for m, model in recognizer.models.items()}
                paths[label]["per_frame_log_likelihood"] = scores
            report[recipe]["viterbi"] = paths
            report[recipe]["transmat"] = {label: np.round(model.transmat_, 3).tolist()
                                          for label, model in recognizer.models.items()}
    text = json.dumps(report, indent=1)
    if len(argv) > 1:
        with open(argv[1], "w", encoding="utf-8") as handle:
            handle.write(text + "\n")
    print(text)
    return report


if __name__ == "__main__":
    main(sys.argv)
