"""Batch runs: 100 clips through ``workbench exaggerate CLIPS/ -o OUT/``, 1 worker process against 2.

The clips are the four bundled ones (walk, wave, punch, kick), each copied 25
times into a temporary folder; the order is the right arm, B = 3 from 1 s for
1 s, the paper's method with the ground constraint and the camera. Every
setting runs ``--repeat`` times into a fresh output folder, alternating the
settings, and the median wall-clock time is reported with the ratio. The
processor time of the one-process run is printed beside its wall-clock time:
far below it, the machine was busy with other work (the workers of --jobs run
in processes this one does not wait for, so theirs cannot be counted here).

Run:  .venv/bin/python benchmarks/batch_speed.py [--clips 100] [--repeat 3] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.pipeline.batch import BatchJob, run_batch  # noqa: E402

CLIPS = ("walk", "wave", "punch", "kick")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clips", type=int, default=100, help="number of clips (default 100)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per setting (default 3)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes to compare with 1 (default 2)")
    args = parser.parse_args(argv)

    job = BatchJob("right_arm", 3.0, 1.0, 1.0)
    with tempfile.TemporaryDirectory() as base:
        folder = Path(base) / "clips"
        folder.mkdir()
        for index in range(args.clips):
            name = CLIPS[index % len(CLIPS)]
            shutil.copy(PROJECT_ROOT / "sample_data" / "clips" / f"{name}.bvh", folder / f"{index:03d}-{name}.bvh")
        times = {1: [], args.jobs: []}
        cpu = {1: [], args.jobs: []}
        for run in range(args.repeat):
            for jobs in times:
                out = Path(base) / f"out-{jobs}-{run}"
                start, start_cpu = time.perf_counter(), _cpu()
                rows = run_batch(job, folder, out, jobs=jobs, progress=None)
                times[jobs].append(time.perf_counter() - start)
                cpu[jobs].append(_cpu() - start_cpu)
                failed = [r for r in rows if r["status"] != "done"]
                if failed:
                    raise SystemExit(f"{len(failed)} clips failed: {failed[0]}")
                shutil.rmtree(out)
    print(f"{args.clips} clips (the 4 bundled ones repeated), right_arm B = 3 over [1, 2] s, "
          f"paper method + ground + camera; median of {args.repeat} runs, on {os.cpu_count()} cores")
    for jobs in times:
        print(f"  --jobs {jobs}: {statistics.median(times[jobs]):7.2f} s wall "
              f"({args.clips / statistics.median(times[jobs]):5.1f} clips/s)"
              + (f", {statistics.median(cpu[jobs]):.2f} s processor" if jobs == 1 else ""))
    ratio = statistics.median(times[1]) / statistics.median(times[args.jobs])
    print(f"  speed-up of --jobs {args.jobs} over --jobs 1: {ratio:.2f}x")
    return 0


def _cpu() -> float:
    usage = os.times()
    return usage.user + usage.system


if __name__ == "__main__":
    raise SystemExit(main())
