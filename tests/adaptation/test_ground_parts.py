"""The ground constraint's parts on inputs small enough to write the answer down:
the result's summary, the parents check, the tree tables, the helper points and
the ground estimate."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from adaptation.figures import FEET, PARENTS, standing, stretch
from workbench.adaptation.ground import (
    GroundResult, SupportPhases, _ancestor_table, _subtree_table, apply_ground_constraint,
    estimate_ground, helper_points,
)

DT = 1.0 / 30.0


def _result(**fields):
    values = dict(positions=np.zeros((4, 17, 3)), support_joint=np.full((4, 2), -1),
                  corrected=np.zeros(4, dtype=bool), feet=FEET)
    values.update(fields)
    return GroundResult(**values)


def test_summary_is_in_metres_under_its_own_names():
    # A clip in centimetres (0.01 m per unit): every length of the summary in metres.
    support = np.array([[True, False], [True, True], [True, False], [False, False]])
    result = _result(support=support, frames_corrected=3, lift=np.array([0.0, -20.0, 5.0, 0.0]),
                     ground=3.0, ground_how="given", lowest_before=-12.0, lowest_after=0.5,
                     penetrating_before=2, case="lower_body", unit_scale=0.01,
                     support_missed=np.array([False, True, True, False]))
    summary = result.summary()
    assert summary == {
        "case": "lower_body", "frames_corrected": 3, "penetrating_frames_before": 2,
        "ground_m": pytest.approx(0.03), "ground_how": "given",
        "lowest_before_m": pytest.approx(-0.12), "lowest_after_m": pytest.approx(0.005),
        "support_frames_missed": 2, "max_lift_m": pytest.approx(0.2),
        "support_fraction": [0.75, 0.25],          # per foot: 3 of 4 frames, 1 of 4
    }


def test_summary_of_an_empty_result():
    result = _result(support=np.zeros((0, 2), dtype=bool), frames_corrected=0, lift=np.zeros(0),
                     ground=0.0, ground_how="empty clip: 0", lowest_before=0.0, lowest_after=0.0,
                     penetrating_before=0, case="upper_body", support_missed=None)
    summary = result.summary()
    assert summary["support_frames_missed"] == 0
    assert summary["max_lift_m"] == 0.0
    assert summary["support_fraction"] == []


def _corrected(parents):
    return apply_ground_constraint(stretch(standing(6), PARENTS, 13, 1.2), standing(6), FEET, parents,
                                   1.0, frame_time=DT)


def test_parents_from_a_skeleton_or_as_floats_give_the_same_result():
    expected = _corrected(PARENTS).positions
    np.testing.assert_array_equal(_corrected(SimpleNamespace(parents=PARENTS)).positions, expected)
    np.testing.assert_array_equal(_corrected([float(p) for p in PARENTS]).positions, expected)


@pytest.mark.parametrize("point, parent", [(2, 2), (5, 9), (4, -2)])
def test_parents_that_do_not_come_first_are_refused(point, parent):
    # A point its own parent (a loop), a parent after its child, or below -1.
    parents = PARENTS.copy()
    parents[point] = parent
    with pytest.raises(ValueError, match=rf"parents\[{point}\] = {parent}: parents must come before "
                                         r"their children \(-1 for a root\)"):
        _corrected(parents)


def test_parents_are_required():
    with pytest.raises(ValueError, match=r"parents are required: a Skeleton or an array of shape \(P,\)"):
        _corrected(None)


def test_tree_tables_of_a_small_tree():
    #   0 -- 1 -- 2
    #    \-- 3
    parents = np.array([-1, 0, 1, 0])
    np.testing.assert_array_equal(_ancestor_table(parents), [[-1, -1], [0, -1], [1, 0], [0, -1]])
    np.testing.assert_array_equal(_subtree_table(parents), [[1, 1, 1, 1], [0, 1, 1, 0],
                                                            [0, 0, 1, 0], [0, 0, 0, 1]])
    lone = _ancestor_table(np.array([-1]))
    assert lone.shape == (1, 1) and lone[0, 0] == -1
    assert _ancestor_table(np.zeros(0, dtype=np.int64)).shape == (0, 1)


def test_helper_points_are_the_still_chain_above_the_first_branch():
    # 0 (a reference point at rest, off the origin) -> 1 (still too) -> 2 (moves half
    # a unit, two children): 0 and 1 are helpers; a second root 5, still, with one
    # still child 6 that ends the chain, is one too.
    parents = np.array([-1, 0, 1, 2, 2, -1, 5])
    original = np.zeros((5, 7, 3))
    original[:, 0] = (0.0, 0.9, 0.0)
    original[:, 1] = (0.3, 0.9, 0.2)
    original[:, 2, 2] = np.linspace(0.0, 0.5, 5)
    original[:, 6] = (1.0, 2.0, 3.0)
    assert helper_points(parents, original) == (0, 1, 5)
    # The first root moving: nothing of its chain is a helper, the other root still is.
    original[:, 0, 0] = np.linspace(0.0, 0.01, 5)
    assert helper_points(parents, original) == (5,)
    # An empty clip: nothing moves.
    assert helper_points(parents, np.zeros((0, 7, 3))) == (0, 1, 5)


def _phases(support, feet=((1, 2),)):
    support = np.asarray(support, dtype=bool)
    return SupportPhases(support=support, joint=np.where(support, 2, -1),
                         contact=np.repeat(support[..., None], 2, axis=2),
                         rest_heights=np.zeros((len(feet), 2)), feet=tuple(feet))


def test_ground_from_the_supporting_foot_and_its_toe_tip():
    # hips 0, ankle 1, toe 2, toe tip 3 (an End Site under the toe), hand 4 lower still.
    parents = np.array([-1, 0, 1, 2, 0])
    original = np.zeros((3, 5, 3))
    original[:, :, 1] = [1.0, 0.10, 0.05, 0.02, 0.01]
    original[2, 1:4, 1] -= 0.04            # the foot lower in frame 2, out of support
    phases = _phases([[True], [True], [False]])
    how = "lowest point of a supporting foot in the original's support phases"
    assert estimate_ground(original, phases, parents) == (pytest.approx(0.02), how)
    assert estimate_ground(original, phases) == (pytest.approx(0.05), how)    # ankle and toe only
    # Z up: the same heights on axis 2.
    z_up = original[..., [0, 2, 1]]
    assert estimate_ground(z_up, phases, parents, up_axis=2) == (pytest.approx(0.02), how)


def test_ground_without_support_is_the_lowest_contact_point():
    original = np.zeros((3, 5, 3))
    original[:, :, 1] = [1.0, 0.10, 0.05, 0.02, 0.01]
    original[1, 2, 1] = 0.04
    assert estimate_ground(original, _phases([[False]] * 3)) == (
        pytest.approx(0.04), "no support phase found: lowest contact point of the original")
    empty = _phases(np.zeros((0, 1)))
    assert estimate_ground(np.zeros((0, 5, 3)), empty) == (0.0, "empty clip: 0")


def test_a_wrong_original_is_named():
    with pytest.raises(ValueError, match="original"):
        apply_ground_constraint(standing(10), np.zeros((5, 17, 3)), FEET, PARENTS, 1.0, frame_time=DT)


def test_penetration_counts_frames_more_than_a_millimetre_under_in_any_unit():
    # In centimetres: the right hand 0.05 cm (0.5 mm) under the floor in frames 0-1,
    # 0.2 cm (2 mm) under in frames 2-4; the floor is at 3 cm (the toes' rest).
    original = standing(8) * 100
    pushed = original.copy()
    pushed[0:2, 8, 1] = 3.0 - 0.05
    pushed[2:5, 8, 1] = 3.0 - 0.2
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 0.01, frame_time=DT)
    assert result.ground == pytest.approx(3.0)
    assert result.penetrating_before == 3
    assert result.lowest_before == pytest.approx(-0.2)
    assert result.case == "upper_body"


def test_lower_body_is_detected_from_a_tenth_of_a_millimetre_of_foot_movement():
    # In centimetres: a foot moved 0.005 cm (0.05 mm) is still; 0.02 cm (0.2 mm) moved.
    original = standing(8) * 100
    for shift, case in ((0.005, "upper_body"), (0.02, "lower_body")):
        pushed = original.copy()
        pushed[:, 16, 2] += shift
        result = apply_ground_constraint(pushed, original, FEET, PARENTS, 0.01, frame_time=DT)
        assert result.case == case, shift


def test_support_and_ground_along_another_up_axis():
    # The figure raised 0.5 m, its left foot stepping up 0.3 m in the middle: with Y
    # up and with Z up (the same figure turned), the same support and ground.
    n = 30
    original = standing(n)
    original[..., 1] += 0.5
    original[10:20, 9:13, 1] += 0.3
    y = apply_ground_constraint(original, None, FEET, PARENTS, 1.0, frame_time=DT)
    assert not y.support[10:20, 0].any() and y.support[:, 1].all()
    assert y.ground == pytest.approx(0.53)
    z_up = original[..., [0, 2, 1]]
    z = apply_ground_constraint(z_up, None, FEET, PARENTS, 1.0, 2, frame_time=DT)
    np.testing.assert_array_equal(z.support, y.support)
    assert z.ground == pytest.approx(0.53)


def test_the_ground_counts_the_toe_tip_below_the_toe():
    # An End Site under the right toe (point 17, 1 cm above the floor at y = 0): the
    # ground is its height, not the toe's 3 cm.
    parents = np.append(PARENTS, 16)
    original = np.concatenate([standing(10), np.tile([[[-0.1, 0.01, 0.15]]], (10, 1, 1))], axis=1)
    result = apply_ground_constraint(original, None, FEET, parents, 1.0, frame_time=DT)
    assert result.ground == pytest.approx(0.01)


def test_defaults_metres_and_a_tenth_of_a_second_of_support():
    # No unit_scale given: metres. The left leg is lifted 0.3 m except in frames
    # 13-18; the first and last of those move fast (central differences), leaving
    # 14-17 still on the floor: 4 frames, 0.13 s at 30 fps, more than the default
    # 0.1 s, so kept as support.
    n = 30
    original = standing(n)
    original[:, 9:13, 1] += 0.3
    original[13:19, 9:13, 1] -= 0.3
    phases = apply_ground_constraint(original, None, FEET, PARENTS, frame_time=DT).support
    np.testing.assert_array_equal(np.flatnonzero(phases[:, 0]), np.arange(14, 18))
    in_cm = apply_ground_constraint(original * 100, None, FEET, PARENTS, 0.01, frame_time=DT).support
    np.testing.assert_array_equal(in_cm, phases)
