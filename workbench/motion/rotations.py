"""Rotations used across the stages, defined once: quaternions are (x, y, z, w),
scipy's order and glTF's and three.js's.

look_at_quaternion         a camera at a position looking at a target (glTF and three.js
                           cameras look down their local -Z with +Y up)
shortest_arc_quaternions   the smallest rotation turning unit vectors a onto b
shortest_arc_matrices      the same as 3 x 3 matrices

scipy.spatial.transform.Rotation converts between the forms; the shortest arc
itself is written here because ``Rotation.align_vectors`` solves one
least-squares problem per call, while the stages need one rotation for each of
F x S vector pairs at once (and a chosen axis when b = -a).
"""

from __future__ import annotations

import numpy as np

__all__ = ["look_at_quaternion", "shortest_arc_quaternions", "shortest_arc_matrices"]

_EPS = 1e-9


def look_at_quaternion(position, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """The orientation (x, y, z, w), shape (4,), of a camera at ``position`` looking at
    ``target`` with ``up`` up in the picture (a camera looks down its own -Z, +Y up).

    When ``up`` is along the view, any side is taken (the picture's roll is free).
    """
    from scipy.spatial.transform import Rotation

    position, target, up = (np.asarray(v, dtype=np.float64) for v in (position, target, up))
    back = position - target
    if np.linalg.norm(back) < _EPS:
        raise ValueError("the camera position and its target coincide: no direction to look in")
    back = back / np.linalg.norm(back)
    side = np.cross(up, back)
    if np.linalg.norm(side) < _EPS:  # looking along up: pick any side
        side = np.cross([0.0, 0.0, 1.0] if abs(back[2]) < 0.9 else [1.0, 0.0, 0.0], back)
    side = side / np.linalg.norm(side)
    return Rotation.from_matrix(np.stack([side, np.cross(back, side), back], axis=1)).as_quat()


def _any_perpendicular(a: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit vector of a (..., 3)."""
    helper = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    k = np.cross(a, helper)
    return k / np.linalg.norm(k, axis=-1, keepdims=True)


def shortest_arc_quaternions(a, b, perpendicular=None) -> np.ndarray:
    """Quaternions (..., 4) of the smallest rotations taking unit vectors a onto b.

    Parameters
    ----------
    a, b : arrays (..., 3) of unit vectors (broadcast against each other)
    perpendicular : array (..., 3), optional
        Unit vectors orthogonal to a: the axis of the half turn used where b = -a
        (any perpendicular axis when not given).

    The quaternion is (a x b, 1 + a . b) normalized: the half-way rotation.
    """
    a, b = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    q = np.concatenate([np.cross(a, b), 1.0 + np.einsum("...i,...i->...", a, b)[..., None]], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    opposite = norm[..., 0] < 1e-6
    q = q / np.maximum(norm, 1e-300)
    if np.any(opposite):
        axis = _any_perpendicular(a) if perpendicular is None else np.broadcast_to(perpendicular, a.shape)
        q[opposite] = np.concatenate([axis[opposite], np.zeros((int(opposite.sum()), 1))], axis=-1)
    return q


def shortest_arc_matrices(a, b, perpendicular=None) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of :func:`shortest_arc_quaternions`."""
    q = shortest_arc_quaternions(a, b, perpendicular)
    # The unit quaternion's matrix written out (scipy's Rotation gives the same;
    # on the few vectors of one recognition its setup costs more than this).
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)
