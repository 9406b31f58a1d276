"""Measure recogniser variants on every protocol that runs here: simulated
people (one-sample per-person protocol), UCR protocols A and B, the bundled
vocabulary. Prints one JSON line per (variant, protocol) as it goes.

    python benchmarks/recipe_search.py [OUT.jsonl]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from workbench.recognition import evaluate

UCR = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "gestures" / "wiimote-ucr"
SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "gestures"

NATIVE = {"n_frames": None, "frame_step": 2, "states_per_frame": 0.5, "trim": True}
VARIANTS = {
    "default": ("default", {}),
    "paper": ("paper", {}),
    "trim": ("default", {"trim": True}),
    "trim+skip1+noise": ("default", {"trim": True, "max_skip": 1, "variance_floor": "noise"}),
    "native+skip2": ("default", dict(NATIVE, max_skip=2)),
    "native+skip2+noise": ("default", dict(NATIVE, max_skip=2, variance_floor="noise")),
    "native+skip1+noise": ("default", dict(NATIVE, max_skip=1, variance_floor="noise")),
    "native+skip2+noise+mean": ("default", dict(NATIVE, max_skip=2, variance_floor="noise",
                                                normalize="mean")),
    "native+skip2+noise+nostd": ("default", dict(NATIVE, max_skip=2, variance_floor="noise",
                                                 standardize=False)),
    "native+skip2+noise+s1": ("default", dict(NATIVE, max_skip=2, variance_floor="noise",
                                              states_per_frame=1.0)),
    "native+skip2+noise+notrim": ("default", dict(NATIVE, max_skip=2, variance_floor="noise",
                                                  trim=False)),
}


def main(argv):
    out = open(argv[1], "a") if len(argv) > 1 else sys.stdout
    names = argv[2].split(",") if len(argv) > 2 else list(VARIANTS)
    protocols = argv[3].split(",") if len(argv) > 3 else ["people", "sample", "ucr-B", "ucr-A"]
    people = evaluate.simulated_people([1, 2, 3], sessions=3, repetitions=4)
    for name in names:
        recipe, params = VARIANTS[name]
        start = time.time()
        rows = [] if "people" not in protocols else [evaluate.evaluate_personal(g, recipe=recipe, params=params, rotations=2,
                                           rejection=False, dtw_variants=["resampled-64-band-0.1"])
                for g in people.values()]
        if rows:
          result = {"variant": name, "protocol": "people",
                  "accuracy": float(np.mean([r["accuracy"] for r in rows])),
                  "worst": float(np.min([r["accuracy"] for r in rows])),
                  "accepted_accuracy": float(np.mean([r["accepted_accuracy"] for r in rows])),
                  "s": time.time() - start}
          print(json.dumps(result), file=out, flush=True)
        if "sample" in protocols:
          r = evaluate.evaluate_sample(SAMPLE, recipe=recipe, params=params,
                                     dtw_variants=["resampled-64-band-0.1"])
          print(json.dumps({"variant": name, "protocol": "sample", "accuracy": r["accuracy"],
                          "accepted_accuracy": r["accepted_accuracy"]}), file=out, flush=True)
        if UCR.exists() and "ucr-B" in protocols:
            for axis in "XYZ":
                r = evaluate.evaluate_ucr(UCR, axis, "B", recipe=recipe, params=params,
                                          rotations=3, dtw_variants=["resampled-64-band-0.1"])
                print(json.dumps({"variant": name, "protocol": f"ucr-B-{axis}",
                                  "accuracy": r["accuracy"],
                                  "accepted_accuracy": r["accepted_accuracy"]}), file=out, flush=True)
        if UCR.exists() and "ucr-A" in protocols:
            r = evaluate.evaluate_ucr(UCR, "X", "A", recipe=recipe, params=params,
                                      dtw_variants=["resampled-64-band-0.1"])
            print(json.dumps({"variant": name, "protocol": "ucr-A-X", "accuracy": r["accuracy"],
                              "accepted_accuracy": r["accepted_accuracy"]}), file=out, flush=True)


if __name__ == "__main__":
    main(sys.argv)
