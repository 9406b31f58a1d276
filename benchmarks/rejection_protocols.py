"""Rejection of gestures outside the vocabulary, measured on every protocol
that has one person's repetitions: simulated people and the bundled
vocabulary (each gesture left out of training in turn; ``evaluate personal``'s
``rejection``), for one recogniser configuration.

    python benchmarks/rejection_protocols.py OUT.json [--people 1,2] [--recipe default] [--set KEY=VALUE ...]

``--set KEY=VALUE`` overrides a recogniser parameter (numbers are read as numbers), for
example ``threshold_rule=own rejection_slack=2.0`` (the previous default).
Simulated people: 3 sessions x 4 repetitions x 10 gestures, the first
performance of each gesture trains; the bundled vocabulary: every performance
in turn trains (5 rotations), rejection on 3 of them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.recognition import evaluate  # noqa: E402

SAMPLE = PROJECT_ROOT / "sample_data" / "gestures"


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
    report["seconds"] = time.time() - start
    summary = {name: {key: r[key] for key in ("accuracy", "accepted_accuracy", "dtw_accuracy")}
               | r["rejection"] for name, r in
               [*(("person " + p, r) for p, r in report["people"].items()),
                ("vocabulary", report["vocabulary"])]}
    report["summary"] = summary
    Path(args.out).write_text(json.dumps(report, indent=1), encoding="utf-8")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
