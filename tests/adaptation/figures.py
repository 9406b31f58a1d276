"""Small figures for the adaptation tests: a 17-point stick figure in metres
(Y up, facing +Z, its left is +X), the feet of real clips found by name, and a
leg or arm stretched about its root joint to push it through the floor.
"""

from __future__ import annotations

import numpy as np

NAMES = ("hips", "spine", "head",
         "l_shoulder", "l_elbow", "l_hand", "r_shoulder", "r_elbow", "r_hand",
         "l_hip", "l_knee", "l_ankle", "l_toe", "r_hip", "r_knee", "r_ankle", "r_toe")
PARENTS = np.array([-1, 0, 1, 1, 3, 4, 1, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15])
REST = np.array([
    (0.0, 1.00, 0.0), (0.0, 1.30, 0.0), (0.0, 1.65, 0.0),
    (0.2, 1.45, 0.0), (0.2, 1.15, 0.0), (0.2, 0.85, 0.0),
    (-0.2, 1.45, 0.0), (-0.2, 1.15, 0.0), (-0.2, 0.85, 0.0),
    (0.1, 0.95, 0.0), (0.1, 0.50, 0.0), (0.1, 0.08, 0.0), (0.1, 0.03, 0.12),
    (-0.1, 0.95, 0.0), (-0.1, 0.50, 0.0), (-0.1, 0.08, 0.0), (-0.1, 0.03, 0.12),
])
FEET = ((11, 12), (15, 16))
R_ARM = (6, 7, 8)
L_ARM = (3, 4, 5)


def standing(n_frames: int = 60) -> np.ndarray:
    """(F, 17, 3) a figure standing still on both feet."""
    return np.repeat(REST[None], n_frames, axis=0).copy()


def subtree(parents, root: int) -> np.ndarray:
    """Indices of root and its descendants."""
    parents = np.asarray(parents)
    inside = np.zeros(len(parents), dtype=bool)
    inside[root] = True
    for i in range(root + 1, len(parents)):
        if parents[i] >= 0 and inside[parents[i]]:
            inside[i] = True
    return np.flatnonzero(inside)


def stretch(positions, parents, root: int, factor) -> np.ndarray:
    """Scale the branch below ``root`` about ``root`` by factor ((F,) or scalar)."""
    out = np.array(positions, dtype=float)
    factor = np.broadcast_to(np.asarray(factor, dtype=float), (out.shape[0],))
    points = subtree(parents, root)
    origin = out[:, root:root + 1, :]
    out[:, points] = origin + factor[:, None, None] * (out[:, points] - origin)
    return out


def bump(n_frames: int, peak: float) -> np.ndarray:
    """(F,) 1 at both ends rising smoothly to ``peak`` in the middle."""
    s = np.sin(np.linspace(0.0, np.pi, n_frames)) ** 2
    return 1.0 + (peak - 1.0) * s


_ANKLES = {"L": ("Foot_L", "LeftFoot", "LeftAnkle"), "R": ("Foot_R", "RightFoot", "RightAnkle")}
_TOES = {"L": ("Toes_L", "LeftToeBase", "LeftToe"), "R": ("Toes_R", "RightToeBase", "RightToe")}


def _first(names, options):
    for option in options:
        if option in names:
            return names.index(option)
    raise KeyError(f"none of {options} in the skeleton")


def clip_feet(skeleton) -> tuple:
    """((ankle, toe) left, (ankle, toe) right) of a CMU or Bandai Namco clip, by name."""
    names = list(skeleton.names)
    return tuple((_first(names, _ANKLES[s]), _first(names, _TOES[s])) for s in ("L", "R"))


def limb_root(parents, end: int) -> int:
    """The joint just below the first branching joint (3+ children) above ``end``:
    the hip of a leg, the collar of an arm."""
    parents = np.asarray(parents)
    n_children = np.bincount(parents[parents >= 0], minlength=len(parents))
    point = end
    while parents[point] >= 0:
        if n_children[parents[point]] >= 3:
            return int(point)
        point = int(parents[point])
    raise ValueError(f"no branching joint above point {end}")
