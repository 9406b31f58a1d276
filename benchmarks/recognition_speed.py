"""Speed of recognition: our Baum-Welch against hmmlearn's GMMHMM ("log" and
"scaling") on the same data in one process, for one model (50 sequences x 40
frames x 3 features, 3 states x 3 full mixtures) and a 10-gesture vocabulary of
them, medians of interleaved runs; the training time of a 10-gesture vocabulary
(target < 0.5 s) and the time to recognise one gesture (target < 2 ms).

Run:  .venv/bin/python benchmarks/recognition_speed.py [--iterations 20] [--runs 5]
Same numbers as `workbench bench --json`. Exits 1 when a ratio is below 20.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from workbench.recognition.benchmark import run_benchmark  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    report = run_benchmark(n_iter=args.iterations, runs=args.runs)
    print(json.dumps(report, indent=1))
    ratios = [case[key] for case in report["cases"].values()
              for key in ("ratio_log", "ratio_scaling")]
    return 0 if min(ratios) >= 20 else 1


if __name__ == "__main__":
    raise SystemExit(main())
