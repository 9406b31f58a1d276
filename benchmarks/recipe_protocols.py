"""Every recipe on every protocol that runs here, beside the strongest DTW:
the table that chooses the default recipe.

Protocols: simulated people (the one-sample per-person protocol: 2 people x
3 sessions x 4 repetitions x 10 gestures, 1 training choice each, rejection
with each gesture left out), the bundled vocabulary (its train/test split),
UCR protocol B (one TRAIN row per class, 2 rows in turn) and A (300 TRAIN
rows), axes X, Y, Z. DTW: every
variant of ``evaluate.DTW_VARIANTS``, the strongest on that protocol counts.

Rule: a recipe's score is its worst ratio ``accuracy / strongest DTW`` over
the protocols (accepted-and-right accuracy for the per-person protocol, the
one the user sees); the default is the recipe with the best worst case.

    python benchmarks/recipe_protocols.py OUT.jsonl [recipe ...] [--protocols people,sample,B,A]

One JSON line per (recipe, protocol), appended to OUT.jsonl as it goes; then
``--table OUT.jsonl`` prints the Markdown table and the rule's choice.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.recognition import evaluate  # noqa: E402
from workbench.recognition.recognizer import RECIPES  # noqa: E402

UCR = PROJECT_ROOT.parent / "shared" / "data" / "gestures" / "wiimote-ucr"
SAMPLE = PROJECT_ROOT / "sample_data" / "gestures"
# Recipes beside the named ones: the directions measured (see the README).
CANDIDATES = dict(RECIPES)
# The sizes that fit in ten minutes per (recipe, protocol) on a loaded 2-core machine.
PEOPLE, ROTATIONS, ROTATIONS_B = (1, 2), 1, 2


def run(recipe: str, protocol: str) -> list[dict]:
    params = dict(CANDIDATES[recipe])
    base = "default"
    rows = []
    start = time.time()
    if protocol == "people":
        people = evaluate.simulated_people(PEOPLE, sessions=3, repetitions=4)
        reports = [evaluate.evaluate_personal(g, recipe=base, params=params, rotations=ROTATIONS,
                                              rejection_rotations=1)
                   for g in people.values()]
        dtw = {name: float(np.mean([r["dtw"][name]["mean"] for r in reports]))
               for name in reports[0]["dtw"]}
        rows.append({"protocol": "people", "accuracy": float(np.mean([r["accuracy"] for r in reports])),
                     "accepted_accuracy": float(np.mean([r["accepted_accuracy"] for r in reports])),
                     "worst_person": float(np.min([r["accuracy"] for r in reports])),
                     "left_out_rejected": float(np.mean([r["rejection"]["left_out_rejected"]
                                                         for r in reports])),
                     "known_rejected": float(np.mean([r["rejection"]["known_rejected"]
                                                      for r in reports])),
                     "dtw": dtw})
    elif protocol == "sample":
        r = evaluate.evaluate_sample(SAMPLE, recipe=base, params=params)
        rows.append({"protocol": "sample", "accuracy": r["accuracy"],
                     "accepted_accuracy": r["accepted_accuracy"], "dtw": r["dtw"]})
    else:
        for axis in "XYZ":
            r = evaluate.evaluate_ucr(UCR, axis, protocol, recipe=base, params=params,
                                      rotations=ROTATIONS_B if protocol == "B" else None)
            dtw = r["dtw"] if protocol == "A" else {k: v["mean"] for k, v in r["dtw"].items()}
            rows.append({"protocol": f"ucr-{protocol}-{axis}", "accuracy": r["accuracy"],
                         "accepted_accuracy": r["accepted_accuracy"], "dtw": dtw,
                         "fit_s": r["seconds"]["fit"]})
    for row in rows:
        row.update(recipe=recipe, seconds=time.time() - start)
    return rows


def table(path) -> str:
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    protocols = list(dict.fromkeys(r["protocol"] for r in rows))
    recipes = list(dict.fromkeys(r["recipe"] for r in rows))
    best_dtw = {p: max(max(r["dtw"].values()) for r in rows if r["protocol"] == p) for p in protocols}
    lines = ["| recipe | " + " | ".join(protocols) + " | worst ratio to DTW |",
             "| --- |" + " --- |" * (len(protocols) + 1)]
    worst = {}
    for recipe in recipes:
        cells, ratios = [], []
        for p in protocols:
            found = [r for r in rows if r["recipe"] == recipe and r["protocol"] == p]
            if not found:
                cells.append("")
                continue
            r = found[-1]
            value = r["accepted_accuracy"] if p == "people" else r["accuracy"]
            ratios.append(value / best_dtw[p])
            cells.append(f"{r['accuracy']:.3f} ({r['accepted_accuracy']:.3f})")
        worst[recipe] = min(ratios) if len(ratios) == len(protocols) else float("nan")
        lines.append(f"| {recipe} | " + " | ".join(cells) + f" | {worst[recipe]:.3f} |")
    dtw_names = {p: max((r for r in rows if r["protocol"] == p),
                        key=lambda r: max(r["dtw"].values()))["dtw"] for p in protocols}
    lines.append("| strongest DTW | " + " | ".join(
        f"{best_dtw[p]:.3f} ({max(dtw_names[p], key=dtw_names[p].get)})" for p in protocols) + " | 1 |")
    complete = {k: v for k, v in worst.items() if np.isfinite(v)}
    if complete:
        lines.append("")
        lines.append(f"Rule (best worst-case ratio): {max(complete, key=complete.get)}")
    return "\n".join(lines)


def main(argv) -> int:
    if argv[1:2] == ["--table"]:
        print(table(argv[2]))
        return 0
    out = argv[1]
    protocols = ["people", "sample", "B", "A"]
    names = []
    for arg in argv[2:]:
        if arg.startswith("--protocols="):
            protocols = arg.split("=", 1)[1].split(",")
        else:
            names.append(arg)
    for recipe in names or list(CANDIDATES):
        for protocol in protocols:
            if protocol in ("A", "B") and not UCR.exists():
                continue
            for row in run(recipe, protocol):
                with open(out, "a", encoding="utf-8") as handle:
                    handle.write(json.dumps(row) + "\n")
                print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
