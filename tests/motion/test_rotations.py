"""The shared rotations against scipy's."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.motion.rotations import look_at_quaternion, shortest_arc_matrices, shortest_arc_quaternions


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_shortest_arc_turns_a_onto_b_by_the_smallest_angle():
    rng = np.random.default_rng(3)
    a, b = _unit(rng.normal(size=(200, 3))), _unit(rng.normal(size=(200, 3)))
    R = shortest_arc_matrices(a, b)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", R, a), b, atol=1e-12)
    angle = Rotation.from_matrix(R).magnitude()
    np.testing.assert_allclose(angle, np.arccos(np.clip(np.einsum("ni,ni->n", a, b), -1, 1)), atol=1e-9)
    for k in range(5):  # scipy's answer for one pair is the same rotation
        expected, _ = Rotation.align_vectors(b[k:k + 1], a[k:k + 1])
        np.testing.assert_allclose(R[k], expected.as_matrix(), atol=1e-9)


def test_opposite_vectors_turn_half_about_the_given_axis():
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    q = shortest_arc_quaternions(a, -a, perpendicular=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(q, [[1, 0, 0, 0], [0, 1, 0, 0]], atol=1e-12)
    R = shortest_arc_matrices(a, -a)  # any perpendicular axis
    np.testing.assert_allclose(np.einsum("nij,nj->ni", R, a), -a, atol=1e-12)


def test_look_at_points_minus_z_at_the_target_with_up_up():
    position, target = np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 0.0])
    R = Rotation.from_quat(look_at_quaternion(position, target)).as_matrix()
    np.testing.assert_allclose(R @ [0, 0, -1], _unit(target - position), atol=1e-12)
    assert (R @ [0, 1, 0])[1] > 0
    down = Rotation.from_quat(look_at_quaternion([0, 5, 0], [0, 0, 0])).as_matrix()
    np.testing.assert_allclose(down @ [0, 0, -1], [0, -1, 0], atol=1e-12)
    with pytest.raises(ValueError, match="coincide"):
        look_at_quaternion(target, target)
