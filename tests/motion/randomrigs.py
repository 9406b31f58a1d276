"""Random skeletons and clips for property tests: any topology, bone lengths,
channel orders (rotation channels in any order, any subset; position channels on
some joints), End Sites, frame counts and frame rates.

Each is drawn from a numpy seed, so a hypothesis test draws the seed (and the
sizes) and the failing example it prints can be rebuilt by hand.
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st

from workbench.motion.skeleton import Motion, Skeleton

ROTATIONS = ("Xrotation", "Yrotation", "Zrotation")
POSITIONS = ("Xposition", "Yposition", "Zposition")
ROTATION_ORDERS = [order for k in (1, 2, 3) for order in itertools.permutations(ROTATIONS, k)]
FRAME_TIMES = (1 / 24, 1 / 30, 1 / 60, 1 / 120, 0.0083333, 0.01)


def random_skeleton(rng: np.random.Generator, n_joints: int, *, every_joint_rotates=False,
                    end_sites=True) -> Skeleton:
    """A random tree of ``n_joints`` joints (parents before children), each leaf ending in
    an End Site (with ``end_sites``); bone lengths 0.5 .. 40 units in any direction.
    The root has position channels, and one joint in five of the others."""
    parents = [-1] + [int(rng.integers(0, j)) for j in range(1, n_joints)]
    names = [f"j{j}" for j in range(n_joints)]
    offsets = [rng.normal(0, 1, 3) * rng.uniform(0.5, 40) / np.sqrt(3) for _ in range(n_joints)]
    offsets[0] = rng.uniform(-50, 50, 3)
    channels = []
    for j in range(n_joints):
        order = ROTATION_ORDERS[int(rng.integers(len(ROTATION_ORDERS)))]
        if not every_joint_rotates and rng.random() < 0.1:
            order = ()
        if j == 0 or rng.random() < 0.2:
            position = tuple(rng.permutation(POSITIONS)) if j else POSITIONS
            mixed = list(position + tuple(order))
            if j and rng.random() < 0.5:
                rng.shuffle(mixed)      # position and rotation channels interleaved
            channels.append(tuple(mixed))
        else:
            channels.append(tuple(order))
    is_end = [False] * n_joints
    if end_sites:
        for leaf in [j for j in range(n_joints) if j not in parents]:
            parents.append(leaf)
            names.append(f"j{leaf}_end")
            offsets.append(rng.normal(0, 5, 3))
            channels.append(())
            is_end.append(True)
    return Skeleton(names=tuple(names), parents=np.array(parents, dtype=np.int64),
                    offsets=np.array(offsets, dtype=np.float64), channels=tuple(channels),
                    is_end_site=np.array(is_end))


def random_values(rng: np.random.Generator, skeleton: Skeleton, n_frames: int,
                  max_degrees: float = 180.0) -> np.ndarray:
    """Channel values (F, C): rotations anywhere in +-max_degrees, positions in +-100."""
    columns = [c for chans in skeleton.channels for c in chans]
    values = np.empty((n_frames, len(columns)))
    for k, name in enumerate(columns):
        if name.endswith("rotation"):
            values[:, k] = rng.uniform(-max_degrees, max_degrees, n_frames)
        else:
            values[:, k] = rng.uniform(-100, 100, n_frames)
    return values


def random_motion(rng: np.random.Generator, n_joints: int, n_frames: int, frame_time: float,
                  **options) -> Motion:
    skeleton = random_skeleton(rng, n_joints, **options)
    return Motion(skeleton=skeleton, values=random_values(rng, skeleton, n_frames),
                  frame_time=frame_time, source="synthetic:random")


seeds = st.integers(0, 2 ** 32 - 1)
joint_counts = st.integers(1, 12)
frame_counts = st.integers(1, 40)
frame_times = st.sampled_from(FRAME_TIMES)


def smooth_values(rng: np.random.Generator, skeleton: Skeleton, n_frames: int,
                  frame_time: float, max_degrees: float = 40.0) -> np.ndarray:
    """Channel values (F, C) that move like a body: each rotation a sinusoid of
    0.2 .. 2 Hz and up to ``max_degrees``, positions drifting slowly."""
    columns = [c for chans in skeleton.channels for c in chans]
    t = np.arange(n_frames)[:, None] * frame_time
    k = len(columns)
    rotating = np.array([c.endswith("rotation") for c in columns])
    values = (rng.uniform(0.2, 1.0, k) * max_degrees
              * np.sin(2 * np.pi * rng.uniform(0.2, 2.0, k) * t + rng.uniform(0, 2 * np.pi, k)))
    drift = rng.normal(0, 20, k) * t + rng.uniform(-10, 10, k)
    return np.where(rotating, values, drift)


def subtree(skeleton: Skeleton, root: int) -> tuple:
    """``root`` and every point below it, parents first."""
    inside = [root]
    for j in range(root + 1, skeleton.n_points):
        if skeleton.parents[j] in inside:
            inside.append(j)
    return tuple(inside)
