"""Speed of the mesh deformation: all frames of a 10 s, 30 fps clip.

Deforms the 16-segment character over 300 frames: the segment world frames, the
direct equations 8-9 for every vertex of every frame, and the morph-target
weights. The clip is the first 300 frames of a 30 fps Bandai Namco clip from
../shared/data/bvh when present, else a synthetic walk on the test rig; the
arm is stretched by a smooth exaggeration so every term is exercised.

Run:  .venv/bin/python benchmarks/mesh_speed.py [--repeat 15]
Prints the median and best times in milliseconds and exits 1 when the best
time misses the 50 ms target. The best of several runs is the criterion (as
``timeit`` advises): on a machine shared by other jobs the median measures the
others' load as much as this code.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from tests.mesh.helpers import (  # noqa: E402
    make_body_map, make_motion_positions, make_skeleton, real_body_map, stretch_result,
)
from workbench.mesh.character import build_character, character_for_motion  # noqa: E402
from workbench.mesh.deform import deform, morph_targets  # noqa: E402

TARGET_MS = 50.0
N_FRAMES = 300
CLIP = PROJECT_ROOT.parent / "shared" / "data" / "bvh" / "bandai" / "kick_normal_001.bvh"


def _clip():
    if CLIP.exists():
        from workbench.motion.bvh import load_bvh
        from workbench.motion.kinematics import forward_kinematics

        motion = load_bvh(CLIP)
        positions = forward_kinematics(motion)[:N_FRAMES]
        bmap = real_body_map(motion.skeleton)
        character = character_for_motion(motion, bmap, positions)
        return CLIP.name, character, bmap, positions, motion.frame_time
    skel = make_skeleton()
    bmap = make_body_map(skel)
    positions = make_motion_positions(skel, N_FRAMES)
    from workbench.motion.kinematics import rest_positions

    character = build_character(skel, bmap, rest_positions(skel), 0.01)
    return "synthetic walk", character, bmap, positions, 1 / 30


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args(argv)
    name, character, bmap, positions, frame_time = _clip()
    n = len(positions)
    result = stretch_result(positions, frame_time, bmap, "right_arm", 3.0,
                            window=(n // 4, 3 * n // 4))
    stages = {"frames": [], "vertices": [], "morph": [], "total": []}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        d = deform(character, result, bmap, expansion=2.0)
        t1 = time.perf_counter()
        vertices = d.local_vertices()
        t2 = time.perf_counter()
        morph_targets(character, d)
        t3 = time.perf_counter()
        for key, value in zip(stages, (t1 - t0, t2 - t1, t3 - t2, t3 - t0)):
            stages[key].append(value * 1e3)
    n_vertices = int(np.prod(vertices.shape[1:3]))
    print(f"clip: {name}, {n} frames at {1 / frame_time:.0f} fps, 16 segments, "
          f"{n_vertices} vertices per frame")
    for key, values in stages.items():
        print(f"{key:>9}: median {statistics.median(values):6.1f} ms, best {min(values):6.1f} ms")
    best = min(stages["total"])
    print(f"target < {TARGET_MS:.0f} ms (best of {args.repeat}): "
          f"{'met' if best < TARGET_MS else 'MISSED'}")
    return 0 if best < TARGET_MS else 1


if __name__ == "__main__":
    sys.exit(main())
