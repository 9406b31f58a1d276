"""Speed of the motion stages on a 10 s, 120 fps, 31-joint clip.

Times BVH parsing and writing, forward kinematics, the body map, each
exaggeration method (the paper's quadratic, the smooth variant, the Cartoon
Animation Filter) for every limb group, and the whole in-memory pipeline of
``workbench exaggerate`` (forward kinematics + exaggeration + ground constraint
+ camera + the export's position channels), against the 100 ms budget for
forward kinematics + exaggeration + ground + camera. The clip and the timer
are those of benchmarks/adaptation_speed.py (the first 1200 frames of CMU
01_01, or the project's walk clip repeated without the real data), which
breaks the ground constraint and the camera down further.

Run:  .venv/bin/python benchmarks/motion_speed.py [--repeat 7] [--window 1.0]
Exits 1 when the pipeline misses the budget.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from adaptation_speed import BUDGET_MS, ten_second_clip, timed  # noqa: E402

from workbench.exaggeration.caf import cartoon_filter  # noqa: E402
from workbench.exaggeration.velocity import ExaggerationOrder, exaggerate  # noqa: E402
from workbench.motion.bodymap import GROUP_NAMES, body_map  # noqa: E402
from workbench.motion.bvh import format_bvh, parse_bvh  # noqa: E402
from workbench.motion.kinematics import forward_kinematics  # noqa: E402
from workbench.pipeline.core import run  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs per step (default 7)")
    parser.add_argument("--window", type=float, default=1.0, help="window length, seconds (default 1)")
    args = parser.parse_args(argv)

    motion, where = ten_second_clip()
    print(f"clip: {where}: {motion.n_frames} frames, {motion.fps:.0f} fps, "
          f"{len(motion.skeleton.joint_indices)} joints, {motion.duration:.1f} s")
    text = format_bvh(motion)
    rows = []
    ms, _ = timed(lambda: format_bvh(motion), args.repeat)
    rows.append(("BVH write (text)", ms))
    ms, _ = timed(lambda: parse_bvh(text), args.repeat)
    rows.append(("BVH read (text, units detected)", ms))
    ms, positions = timed(lambda: forward_kinematics(motion), args.repeat)
    rows.append(("forward kinematics", ms))
    ms, bmap = timed(lambda: body_map(motion.skeleton, positions[0]), args.repeat)
    rows.append((f"body map ({body_map(motion.skeleton, positions[0]).how})", ms))
    worst = {}
    for method in ("paper", "smooth", "caf"):
        times = []
        for group in GROUP_NAMES:
            order = ExaggerationOrder(group, 3.0, 2.0, args.window, smooth=method == "smooth")
            if method == "caf":
                ms, _ = timed(lambda: cartoon_filter(positions, motion.frame_time, bmap, order, 2.0), args.repeat)
            else:
                ms, _ = timed(lambda: exaggerate(positions, motion.frame_time, bmap, order), args.repeat)
            times.append((ms, group))
        slowest = max(times)
        worst[method] = slowest[0]
        rows.append((f"exaggeration {method}: slowest group {slowest[1]}", slowest[0]))
    pipeline, exporting = [], []
    for group in GROUP_NAMES:
        order = ExaggerationOrder(group, 3.0, 2.0, args.window)
        ms, outcome = timed(lambda: run(motion, order), args.repeat)
        pipeline.append((ms, group, outcome))
        exporting.append(timed(lambda: run(motion, order).exported, args.repeat)[0])
    ms, group, outcome = max(pipeline, key=lambda row: row[0])
    # The machine may be shared: the processor time of the slowest group as well.
    order = ExaggerationOrder(group, 3.0, 2.0, args.window)
    start = time.process_time()
    for _ in range(args.repeat):
        run(motion, order)
    cpu_ms = (time.process_time() - start) / args.repeat * 1000.0
    rows.append(("with the export's position channels, slowest group", max(exporting)))
    rows.append((f"pipeline FK + body map + exaggeration + ground + camera, slowest ({group})", ms))
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:8.2f} ms")
    print(f"pipeline processor time (mean, {group}): {cpu_ms:.2f} ms")
    print(f"budget {BUDGET_MS:.0f} ms for the pipeline (wall-clock median): {'ok' if ms < BUDGET_MS else 'MISSED'}")
    summary = outcome.summary
    print(f"{group}: {summary['frames_changed']} frames changed, largest stretch "
          f"{summary['largest_stretch']}, {summary['fallbacks']} fall-backs")
    return 0 if ms < BUDGET_MS else 1


if __name__ == "__main__":
    raise SystemExit(main())
