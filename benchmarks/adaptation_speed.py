"""Speed of the adaptation stage on a 10 s, 120 fps, 31-joint clip:
forward kinematics, the exaggeration, the ground constraint and the camera,
against the budget of 100 ms for all four.

The clip is the first 1200 frames of the CMU clip 01_01 in ../shared/data/bvh
(31 joints, 120 fps); without the real data the project's own walk clip is
repeated to 1200 frames at 120 fps (its joint count is printed). Each step is
timed several times and the median is printed.

Run:  .venv/bin/python benchmarks/adaptation_speed.py [--repeat 15] [--group right_leg]
Exits 1 when the total misses the budget.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.adaptation.camera import auto_camera, classic_views  # noqa: E402
from workbench.adaptation.ground import apply_ground_constraint, support_phases  # noqa: E402
from workbench.motion.bodymap import body_map  # noqa: E402
from workbench.motion.bvh import load_bvh  # noqa: E402
from workbench.motion.kinematics import forward_kinematics  # noqa: E402

CMU_CLIP = PROJECT_ROOT.parent / "shared" / "data" / "bvh" / "cmu" / "01_01.bvh"
N_FRAMES = 1200
FRAME_TIME = 1.0 / 120.0
BUDGET_MS = 100.0


def ten_second_clip():
    """(Motion, where it came from) with 1200 frames at 120 fps."""
    if CMU_CLIP.exists():
        motion = load_bvh(CMU_CLIP)
        return replace(motion, values=motion.values[:N_FRAMES]), f"{CMU_CLIP.name}, first {N_FRAMES} frames"
    from workbench.motion.sample_clips import make_clip
    motion = make_clip("walk")
    index = np.arange(N_FRAMES) % motion.n_frames
    return replace(motion, values=motion.values[index], frame_time=FRAME_TIME), \
        "the project's walk clip repeated (no ../shared/data)"


def timed(function, repeat: int):
    """(median milliseconds, last result)."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(times), result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=15, help="runs per step (default 15)")
    parser.add_argument("--group", default="right_leg", help="limb group to exaggerate (default right_leg)")
    parser.add_argument("--magnitude", type=float, default=3.0)
    args = parser.parse_args(argv)

    motion, where = ten_second_clip()
    skeleton = motion.skeleton
    n_joints = len(skeleton.joint_indices)
    print(f"clip: {where}: {motion.n_frames} frames, {motion.fps:.0f} fps, {n_joints} joints "
          f"({skeleton.n_points} points with End Sites), {motion.duration:.1f} s")
    body = body_map(skeleton)
    rows = []

    ms, positions = timed(lambda: forward_kinematics(motion), args.repeat)
    rows.append(("forward kinematics", ms, True))

    try:
        from workbench.exaggeration.velocity import ExaggerationOrder, exaggerate
    except ImportError:
        exaggerated, original = positions, positions
        rows.append(("exaggeration (module missing: skipped)", 0.0, True))
    else:
        order = ExaggerationOrder(args.group, args.magnitude, 2.0, 4.0)
        ms, result = timed(lambda: exaggerate(positions, motion.frame_time, body, order), args.repeat)
        exaggerated, original = result.positions, result.original
        rows.append((f"exaggeration ({args.group}, B = {args.magnitude:g}, 4 s window)", ms, True))

    ms, _ = timed(lambda: support_phases(original, body, motion.unit_scale, motion.frame_time), args.repeat)
    rows.append(("  of which support phases", ms, False))
    ms, ground = timed(lambda: apply_ground_constraint(exaggerated, original, body, skeleton, motion.unit_scale,
                                                        frame_time=motion.frame_time), args.repeat)
    rows.append(("ground constraint (support phases + correction)", ms, True))
    final = ground.positions
    ms, camera = timed(lambda: auto_camera(final, motion.frame_time, body, args.group, (240, 720),
                                           unit_scale=motion.unit_scale), args.repeat)
    rows.append(("automatic camera (4 s window)", ms, True))
    ms, _ = timed(lambda: classic_views(final, body, args.group), args.repeat)
    rows.append(("  classic views (not in the budget)", ms, False))

    width = max(len(name) for name, _, _ in rows)
    for name, ms, _ in rows:
        print(f"{name:<{width}}  {ms:8.2f} ms")
    total = sum(ms for _, ms, counted in rows if counted)
    print(f"{'total (counted steps)':<{width}}  {total:8.2f} ms   budget {BUDGET_MS:.0f} ms: "
          f"{'ok' if total < BUDGET_MS else 'MISSED'}")
    print(f"ground: {ground.case}, {ground.frames_corrected} frames corrected, "
          f"{ground.penetrating_before} penetrating before, lowest after {ground.lowest_after * motion.unit_scale:.4f} m")
    print(f"camera: direction {np.round(camera.direction, 3).tolist()}, {camera.how}")
    return 0 if total < BUDGET_MS else 1


if __name__ == "__main__":
    raise SystemExit(main())
