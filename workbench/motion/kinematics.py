"""Forward kinematics, vectorized over frames.

Glossary (shapes)
-----------------
F frames, J points (joints and End Sites), C channels.

values      (F, C)       channel values (degrees, file units)
local_R     (F, J, 3, 3) each point's rotation in its parent's frame
global_R    (F, J, 3, 3) each point's rotation in the world
positions   (F, J, 3)    world positions in file units

A joint's local transform is ``T(t) R`` where the translation t is its OFFSET,
with any position channels replacing the matching OFFSET components, and R is
the product of its rotation channels in the order they are listed (for
``Zrotation Xrotation Yrotation``, R = Rz Rx Ry acting on column vectors).
Then ``p_j = p_parent + R_parent t_j`` and ``R_j = R_parent R_local_j``.

Only the joints are looped over (in topological order, parents first); every
operation inside the loop works on all frames at once.
"""

from __future__ import annotations

import numpy as np

from workbench.motion.skeleton import Motion, Skeleton

__all__ = [
    "forward_kinematics", "forward_kinematics_values", "forward_kinematics_full",
    "channel_columns", "local_translations", "local_rotations", "rest_positions",
    "axis_rotation",
]

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def axis_rotation(axis: str, degrees: np.ndarray) -> np.ndarray:
    """Rotation matrices about one axis.

    Parameters
    ----------
    axis : "X", "Y" or "Z"
    degrees : array, shape (F,)

    Returns
    -------
    array, shape (F, 3, 3)
    """
    radians = np.deg2rad(np.asarray(degrees, dtype=np.float64))
    c, s = np.cos(radians), np.sin(radians)
    out = np.zeros(radians.shape + (3, 3))
    i = _AXIS[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    out[..., i, i] = 1.0
    out[..., j, j] = c
    out[..., k, k] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    return out


def channel_columns(skeleton: Skeleton) -> list[dict]:
    """For each point, a dict channel name -> column in the values array."""
    columns, start = [], 0
    for chans in skeleton.channels:
        columns.append({name: start + i for i, name in enumerate(chans)})
        start += len(chans)
    return columns


def local_translations(skeleton: Skeleton, values: np.ndarray) -> np.ndarray:
    """Each point's translation in its parent's frame.

    Returns
    -------
    array, shape (F, J, 3): the OFFSET, with position channels replacing it.
    """
    values = np.asarray(values, dtype=np.float64)
    n_frames = values.shape[0]
    out = np.broadcast_to(np.asarray(skeleton.offsets, dtype=np.float64),
                          (n_frames, skeleton.n_points, 3)).copy()
    for index, columns in enumerate(channel_columns(skeleton)):
        for axis, component in _AXIS.items():
            column = columns.get(f"{axis}position")
            if column is not None:
                out[:, index, component] = values[:, column]
    return out


def local_rotations(skeleton: Skeleton, values: np.ndarray) -> np.ndarray:
    """Each point's rotation in its parent's frame, shape (F, J, 3, 3)."""
    values = np.asarray(values, dtype=np.float64)
    n_frames = values.shape[0]
    out = np.broadcast_to(np.eye(3), (n_frames, skeleton.n_points, 3, 3)).copy()
    start = 0  # the first column of the joint's channels, accumulated: linear in J
    for index, chans in enumerate(skeleton.channels):
        columns = channel_columns_for(chans)
        rotation = None
        first, start = start, start + len(chans)
        for name, offset in columns:
            step = axis_rotation(name[0], values[:, first + offset])
            rotation = step if rotation is None else rotation @ step
        if rotation is not None:
            out[:, index] = rotation
    return out


def channel_columns_for(chans: tuple) -> list[tuple[str, int]]:
    """The rotation channels of one joint with their position in its channel list."""
    return [(name, i) for i, name in enumerate(chans) if name.endswith("rotation")]


def forward_kinematics_values(skeleton: Skeleton, values: np.ndarray,
                              return_rotations: bool = False):
    """Global positions (and optionally rotations) from raw channel values.

    Parameters
    ----------
    skeleton : Skeleton
    values : array, shape (F, C)
    return_rotations : bool

    Returns
    -------
    positions : array, shape (F, J, 3), file units
    global_R : array, shape (F, J, 3, 3), only when ``return_rotations``
    """
    values = np.atleast_2d(np.asarray(values, dtype=np.float64))
    n_channels = sum(len(c) for c in skeleton.channels)
    if values.shape[1] != n_channels:
        raise ValueError(f"values have {values.shape[1]} columns, the skeleton has {n_channels} channels")
    translations = local_translations(skeleton, values)
    rotations = local_rotations(skeleton, values)
    parents = np.asarray(skeleton.parents)
    n_frames = values.shape[0]
    positions = np.empty((n_frames, skeleton.n_points, 3))
    global_rotations = np.empty((n_frames, skeleton.n_points, 3, 3))
    for index, parent in enumerate(parents):
        if parent < 0:
            positions[:, index] = translations[:, index]
            global_rotations[:, index] = rotations[:, index]
        else:
            parent_rotation = global_rotations[:, parent]
            positions[:, index] = positions[:, parent] + np.einsum(
                "fij,fj->fi", parent_rotation, translations[:, index])
            global_rotations[:, index] = parent_rotation @ rotations[:, index]
    if return_rotations:
        return positions, global_rotations
    return positions


def forward_kinematics(motion: Motion) -> np.ndarray:
    """Global positions of every point in every frame.

    Returns
    -------
    array, shape (F, J, 3), in file units (times ``motion.unit_scale`` for meters)
    """
    return forward_kinematics_values(motion.skeleton, motion.values)


def forward_kinematics_full(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """Positions (F, J, 3) and global rotations (F, J, 3, 3)."""
    return forward_kinematics_values(motion.skeleton, motion.values, return_rotations=True)


def rest_positions(skeleton: Skeleton) -> np.ndarray:
    """Positions of the rest pose (all channels zero, OFFSETs only), shape (J, 3)."""
    parents = np.asarray(skeleton.parents)
    out = np.zeros((skeleton.n_points, 3))
    offsets = np.asarray(skeleton.offsets, dtype=np.float64)
    for index, parent in enumerate(parents):
        out[index] = offsets[index] if parent < 0 else out[parent] + offsets[index]
    return out
