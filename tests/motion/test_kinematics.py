"""Forward kinematics against scipy.spatial.transform.Rotation on random rigs.

The reference FK below is written from the BVH definition (bvh.md in the notes):
rotation channels compose in the order listed, intrinsically (``Zrotation
Xrotation Yrotation`` is R = Rz Rx Ry on column vectors), which is what scipy's
upper-case axis sequences mean; position channels replace the OFFSET's
components; p_j = p_parent + R_parent t_j, R_j = R_parent R_local.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from workbench.motion.kinematics import (
    axis_rotation, channel_columns, forward_kinematics, forward_kinematics_full,
    forward_kinematics_values, local_rotations, local_translations, rest_positions,
)

from .randomrigs import (
    frame_counts, frame_times, joint_counts, random_motion, random_skeleton, random_values, seeds,
)


def scipy_forward_kinematics(skeleton, values):
    """(F, J, 3) positions and (F, J) scipy Rotations, one joint at a time."""
    values = np.atleast_2d(values)
    n_frames = values.shape[0]
    positions = np.zeros((n_frames, skeleton.n_points, 3))
    rotations = []
    column = 0
    for j, parent in enumerate(skeleton.parents):
        translation = np.tile(np.asarray(skeleton.offsets[j], dtype=float), (n_frames, 1))
        axes, angles = "", []
        for name in skeleton.channels[j]:
            if name.endswith("position"):
                translation[:, "XYZ".index(name[0])] = values[:, column]
            else:
                axes += name[0]
                angles.append(values[:, column])
            column += 1
        local = (Rotation.from_euler(axes, np.stack(angles, axis=1), degrees=True) if axes
                 else Rotation.identity(n_frames))
        if parent < 0:
            positions[:, j] = translation
            rotations.append(local)
        else:
            positions[:, j] = positions[:, parent] + rotations[parent].apply(translation)
            rotations.append(rotations[parent] * local)
    return positions, rotations


@given(seed=seeds, n_joints=joint_counts, n_frames=frame_counts, frame_time=frame_times)
def test_forward_kinematics_matches_scipy_on_random_rigs(seed, n_joints, n_frames, frame_time):
    rng = np.random.default_rng(seed)
    motion = random_motion(rng, n_joints, n_frames, frame_time)
    expected, expected_rotations = scipy_forward_kinematics(motion.skeleton, motion.values)
    positions, rotations = forward_kinematics_full(motion)
    assert positions.shape == (n_frames, motion.skeleton.n_points, 3)
    np.testing.assert_allclose(positions, expected, rtol=0, atol=1e-9)
    for j, rotation in enumerate(expected_rotations):
        np.testing.assert_allclose(rotations[:, j], rotation.as_matrix(), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(forward_kinematics(motion), positions)


@given(axis=st.sampled_from("XYZ"), degrees=st.lists(st.floats(-720, 720), min_size=1, max_size=5))
def test_axis_rotation_matches_scipy(axis, degrees):
    expected = Rotation.from_euler(axis, np.array(degrees)[:, None], degrees=True).as_matrix()
    np.testing.assert_allclose(axis_rotation(axis, np.array(degrees)), expected, atol=1e-12)


def test_axis_rotation_by_hand():
    # A quarter turn about z takes x to y; about x takes y to z; about y takes z to x.
    np.testing.assert_allclose(axis_rotation("Z", np.array([90.0]))[0] @ [1, 0, 0], [0, 1, 0],
                               atol=1e-15)
    np.testing.assert_allclose(axis_rotation("X", np.array([90.0]))[0] @ [0, 1, 0], [0, 0, 1],
                               atol=1e-15)
    np.testing.assert_allclose(axis_rotation("Y", np.array([90.0]))[0] @ [0, 0, 1], [1, 0, 0],
                               atol=1e-15)
    np.testing.assert_allclose(axis_rotation("X", np.array([30.0]))[0],
                               [[1, 0, 0], [0, np.sqrt(3) / 2, -0.5], [0, 0.5, np.sqrt(3) / 2]])


def test_two_bones_by_hand():
    # Root at (1, 2, 3) turned 90 degrees about z; a child 10 units along x; its End
    # Site 5 units along x, the child bent 90 degrees about y.
    from workbench.motion.skeleton import Skeleton

    skeleton = Skeleton(names=("root", "arm", "arm_end"), parents=np.array([-1, 0, 1]),
                        offsets=np.array([[0, 0, 0], [10, 0, 0], [5, 0, 0]], dtype=float),
                        channels=(("Xposition", "Yposition", "Zposition", "Zrotation"),
                                  ("Yrotation",), ()),
                        is_end_site=np.array([False, False, True]))
    positions = forward_kinematics_values(skeleton, np.array([[1, 2, 3, 90, 90]], dtype=float))
    np.testing.assert_allclose(positions[0], [[1, 2, 3], [1, 12, 3], [1, 12, -2]], atol=1e-12)
    np.testing.assert_allclose(rest_positions(skeleton), [[0, 0, 0], [10, 0, 0], [15, 0, 0]])


def test_local_parts_and_columns():
    rng = np.random.default_rng(7)
    skeleton = random_skeleton(rng, 6)
    values = random_values(rng, skeleton, 4)
    columns = channel_columns(skeleton)
    flat = [c for chans in skeleton.channels for c in chans]
    for j, chans in enumerate(skeleton.channels):
        assert list(columns[j]) == list(chans)
        assert [flat[k] for k in columns[j].values()] == list(chans)
    translations = local_translations(skeleton, values)
    rotations = local_rotations(skeleton, values)
    for j, chans in enumerate(skeleton.channels):
        expected = np.tile(skeleton.offsets[j], (4, 1))
        axes, angles = "", []
        for name, k in columns[j].items():
            if name.endswith("position"):
                expected[:, "XYZ".index(name[0])] = values[:, k]
            else:
                axes += name[0]
                angles.append(values[:, k])
        np.testing.assert_array_equal(translations[:, j], expected)
        matrix = (Rotation.from_euler(axes, np.stack(angles, 1), degrees=True).as_matrix() if axes
                  else np.broadcast_to(np.eye(3), (4, 3, 3)))
        np.testing.assert_allclose(rotations[:, j], matrix, atol=1e-12)


def test_wrong_column_count_is_refused():
    rng = np.random.default_rng(1)
    skeleton = random_skeleton(rng, 3, every_joint_rotates=True)
    n = sum(len(c) for c in skeleton.channels)
    with pytest.raises(ValueError, match=f"values have {n + 1} columns, the skeleton has {n} channels"):
        forward_kinematics_values(skeleton, np.zeros((2, n + 1)))
    positions = forward_kinematics_values(skeleton, np.zeros(n))      # one frame, 1-D
    assert positions.shape == (1, skeleton.n_points, 3)


def test_rest_pose_of_a_rig_whose_root_is_off_the_origin_and_offsets_given_as_integers():
    # Root OFFSET (0, 95, 0); its child 10 along x, that child's End Site 5 along y.
    # Integer OFFSETs still take a fractional position channel.
    from workbench.motion.skeleton import Skeleton

    skeleton = Skeleton(names=("hips", "leg", "leg_end"), parents=np.array([-1, 0, 1]),
                        offsets=np.array([[0, 95, 0], [10, 0, 0], [0, 5, 0]]),
                        channels=(("Xposition", "Yposition", "Zposition"), (), ()),
                        is_end_site=np.array([False, False, True]))
    np.testing.assert_allclose(rest_positions(skeleton), [[0, 95, 0], [10, 95, 0], [10, 100, 0]])
    positions = forward_kinematics_values(skeleton, np.array([[1.5, 90.25, -0.5]]))
    np.testing.assert_allclose(positions[0], [[1.5, 90.25, -0.5], [11.5, 90.25, -0.5],
                                              [11.5, 95.25, -0.5]], atol=1e-12)


def test_axis_rotation_of_single_precision_angles_is_computed_in_double():
    # Angles read as float32 (33.3 degrees is not exact in either precision): the
    # rotation is the double-precision one of the same float32 value.
    degrees = np.array([33.3, -71.7], dtype=np.float32)
    expected = Rotation.from_euler("z", degrees.astype(np.float64)[:, None], degrees=True).as_matrix()
    np.testing.assert_allclose(axis_rotation("Z", degrees), expected, rtol=0, atol=1e-15)
