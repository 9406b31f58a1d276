"""Accuracy on the real Wii Remote data (UCR GestureWiimote X, Y, Z) beside
1-NN DTW, for protocols A (300 TRAIN rows) and B (one row per class + noise),
for the named configurations.

Run:  .venv/bin/python benchmarks/recognition_accuracy.py [--axes XYZ]
      [--protocols AB] [--configs default paper]
Prints one line per run and a JSON list at the end; exits 1 when protocol A
with the default configuration misses the published DTW accuracy on an axis.
Several minutes on a loaded 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.recognition.evaluate import PUBLISHED_DTW, evaluate_ucr  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--path", default=str(PROJECT_ROOT.parent / "shared" / "data" / "gestures"
                                              / "wiimote-ucr"))
    parser.add_argument("--axes", default="XYZ")
    parser.add_argument("--protocols", default="AB")
    parser.add_argument("--configs", nargs="+", default=["default", "paper"])
    args = parser.parse_args()
    rows, failed = [], False
    for config in args.configs:
        for protocol in args.protocols:
            for axis in args.axes:
                report = evaluate_ucr(args.path, axis, protocol, recipe=config)
                row = {"config": config, "protocol": protocol, "axis": axis,
                       "accuracy": report["accuracy"], "dtw_accuracy": report["dtw_accuracy"],
                       "published_dtw": PUBLISHED_DTW[axis], "fit_s": report["seconds"]["fit"]}
                rows.append(row)
                print(f"{config:8s} {protocol} {axis}: accuracy {row['accuracy']:.3f}  "
                      f"DTW here {row['dtw_accuracy']:.3f}  published DTW {row['published_dtw']:.3f}",
                      flush=True)
                if config == "default" and protocol == "A" and row["accuracy"] <= PUBLISHED_DTW[axis]:
                    failed = True
    print(json.dumps(rows, indent=1))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
