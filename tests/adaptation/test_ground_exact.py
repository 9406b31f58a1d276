"""The ground constraint on inputs that sit exactly on its thresholds.

Every value here is a dyadic number (or a quotient of a number by itself), so the
heights, speeds and differences the module compares are computed without rounding
and land exactly on the line: a strict comparison must leave the frame out, and a
step of the smallest size past the line must take it in. The expected answers are
worked out by hand from the module's documented rules."""

from __future__ import annotations

import numpy as np
import pytest

from adaptation.test_ground_oracle import _speeds
from workbench.adaptation.ground import apply_ground_constraint, support_phases

DT = 1.0 / 32.0           # seconds per frame: central differences divide by 1/16 exactly
N = 10

# ---------------------------------------------------------------- support detection


def _foot(toe):
    """(N, 3, 3) a still root, an ankle that is never slow (1 m per frame) and the toe
    given as (N, 3) positions, in metres."""
    positions = np.zeros((N, 3, 3))
    positions[:, 0, 1] = 1.0
    positions[:, 1, 0] = np.arange(N, dtype=float)
    positions[:, 1, 1] = 0.5
    positions[:, 2] = toe
    return positions


def _toe(heights, xs=None):
    toe = np.zeros((N, 3))
    toe[:, 1] = heights
    if xs is not None:
        toe[:, 0] = xs
    return toe


STEP = np.arange(N) >= 5  # frames 5-9


@pytest.mark.parametrize("toe, options, speeds, contact", [
    # On the floor in frames 0-4, standing still exactly 6.25 cm higher in frames 5-9 (the
    # step is fast: 1 m/s in frames 4-5). With no hysteresis a height exactly at the
    # threshold is not a contact.
    (_toe(np.where(STEP, 0.0625, 0.0)), dict(height_threshold=0.0625, hysteresis=1.0),
     [0, 0, 0, 0, 1, 1, 0, 0, 0, 0], [1, 1, 1, 1, 0, 0, 0, 0, 0, 0]),
    # A slow step (1.5 m/s against 4 m/s) up to exactly 1.5 x 6.25 cm: the contact, held
    # by the hysteresis up to frame 5, ends where the loose height is reached.
    (_toe(np.where(np.arange(N) >= 6, 0.09375, 0.0)),
     dict(height_threshold=0.0625, speed_threshold=4.0, hysteresis=1.5),
     [0, 0, 0, 0, 0, 1.5, 1.5, 0, 0, 0], [1, 1, 1, 1, 1, 1, 0, 0, 0, 0]),
    # Sliding on the floor at exactly the speed threshold (1/64 m per 1/32 s): never a contact.
    (_toe(0.0, np.arange(N) / 64.0), dict(speed_threshold=0.5, hysteresis=1.0),
     [0.5] * N, [0] * N),
    # Still, then sliding: 0.25 m/s in frame 4 (not strict, loose), then exactly twice that,
    # the loose speed, from frame 5: the contact ends at frame 5.
    (_toe(0.0, np.maximum(np.arange(N) - 4, 0) / 64.0), dict(speed_threshold=0.25, hysteresis=2.0),
     [0, 0, 0, 0, 0.25, 0.5, 0.5, 0.5, 0.5, 0.5], [1, 1, 1, 1, 1, 0, 0, 0, 0, 0]),
])
def test_a_height_or_a_speed_exactly_at_a_threshold_is_not_a_contact(toe, options, speeds, contact):
    positions = _foot(toe)
    np.testing.assert_array_equal(_speeds(positions[:, 2], DT), speeds)   # exact, as claimed
    phases = support_phases(positions, ((1, 2),), 1.0, DT, min_duration=0.0, **options)
    assert phases.rest_heights[0, 1] == 0.0
    np.testing.assert_array_equal(phases.contact[:, 0, 1], np.array(contact, dtype=bool))
    assert not phases.contact[:, 0, 0].any()                   # the ankle is never slow
    np.testing.assert_array_equal(phases.support[:, 0], np.array(contact, dtype=bool))


@pytest.mark.parametrize("step, rest", [(1 / 64, 0.5), (1 / 128, 0.25)])
def test_frames_exactly_at_the_speed_threshold_are_not_slow(step, rest):
    # The toe stands still at 50 cm in frames 0-3, then slides at 25 cm from frame 4 by
    # `step` a frame (0.5 or 0.25 m/s in frames 5-9). With a 0.5 m/s threshold, exactly
    # 0.5 is not slow: the resting height is the 5th percentile of the 3 still frames
    # (0.5); at 0.25 m/s the sliding frames are slow too and bring it to 0.25.
    xs = np.where(np.arange(N) >= 4, 1.0 + (np.arange(N) - 4) * step, 0.0)
    positions = _foot(_toe(np.where(np.arange(N) >= 4, 0.25, 0.5), xs))
    speeds = _speeds(positions[:, 2], DT)
    np.testing.assert_array_equal(speeds[[0, 1, 2]], 0.0)
    np.testing.assert_array_equal(speeds[5:], step * 32)
    phases = support_phases(positions, ((1, 2),), 1.0, DT, speed_threshold=0.5, min_duration=0.0)
    assert phases.rest_heights[0, 1] == rest


# ---------------------------------------------------------------- the correction

# A hip, one leg and one arm whose hand is 1e12 units out along X: a frame then counts
# as corrected when it moved by more than 1e-12 x 1e12 = 1 unit. Heights are dyadic.
#   0 hips -> 1 knee -> 2 ankle -> 3 toe;  0 hips -> 4 shoulder -> 5 hand
FAR_PARENTS = np.array([-1, 0, 1, 2, 0, 4])
FAR_REST = np.array([(0.0, 1.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.125, 0.0), (0.0, 0.0625, 0.125),
                     (0.25, 1.5, 0.0), (1e12, 1.0, 0.0)])


@pytest.mark.parametrize("sunk, corrected", [(0.5, False), (1.0, False), (2.0, True)])
def test_a_frame_is_corrected_when_it_moved_by_more_than_a_relative_rounding(sunk, corrected):
    # The whole figure pushed down by `sunk`: the lift brings it back exactly; the
    # frames moved by `sunk`, which is more than 1e-12 of the largest coordinate
    # (1e12 units) only for 2.
    original = np.repeat(FAR_REST[None], 3, axis=0)
    pushed = original.copy()
    pushed[..., 1] -= sunk
    result = apply_ground_constraint(pushed, original, ((2, 3),), FAR_PARENTS, frame_time=DT)
    assert result.case == "lower_body"
    np.testing.assert_array_equal(result.lift, sunk)
    np.testing.assert_array_equal(result.positions, original)
    np.testing.assert_array_equal(result.corrected, corrected)
    assert result.frames_corrected == (3 if corrected else 0)


@pytest.mark.parametrize("raised, missed", [(1.0, False), (2.0, True)])
def test_a_support_joint_lifted_by_exactly_a_micrometre_is_not_missed(raised, missed):
    # In micrometres (unit_scale 1e-6, so 1e-6 m is exactly 1 unit): the root ankle rests
    # at 30000, the floor is given `raised` units above it; the body is lifted onto it.
    parents = np.array([-1, 0, 0, 2])
    rest = np.array([(0.0, 30000.0, 0.0), (0.0, 50000.0, 100000.0), (0.0, 900000.0, 0.0),
                     (0.0, 1600000.0, 0.0)])
    original = np.repeat(rest[None], 4, axis=0)
    result = apply_ground_constraint(original, None, ((0, 1),), parents, 1e-6, frame_time=DT,
                                     ground=30000.0 + raised, lower_body=True)
    expected = original.copy()
    expected[..., 1] += raised
    np.testing.assert_array_equal(result.positions, expected)
    np.testing.assert_array_equal(result.support_missed, missed)


# Two legs standing with their toes on the floor; heights span exactly 1, so the
# rounding tolerance of the lift is exactly 1e-9.
#   0 hips -> 1 knee -> 2 ankle -> 3 toe;  0 hips -> 4 knee -> 5 ankle -> 6 toe
TWO_PARENTS = np.array([-1, 0, 1, 2, 0, 4, 5])
TWO_FEET = ((2, 3), (5, 6))
TWO_REST = np.array([(0.0, 1.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.125, 0.0), (0.0, 0.0, 0.125),
                     (0.25, 0.5, 0.0), (0.25, 0.125, 0.0), (0.25, 0.0, 0.125)])


@pytest.mark.parametrize("sunk, shrunk", [(1e-9, False), (2e-9, True)])
def test_a_second_foot_exactly_the_tolerance_too_low_is_left_alone(sunk, shrunk):
    # The right toe `sunk` lower, the left foot where it was: no lift. A right toe more
    # than the tolerance (1e-9) lower than the lift puts it is shrunk back onto its
    # original height (0) about the ankle; exactly the tolerance is left.
    original = np.repeat(TWO_REST[None], 3, axis=0)
    pushed = original.copy()
    pushed[:, 6, 1] = -sunk
    result = apply_ground_constraint(pushed, original, TWO_FEET, TWO_PARENTS, frame_time=DT,
                                     lower_body=True)
    assert result.ground == 0.0
    np.testing.assert_array_equal(result.lift, 0.0)
    if shrunk:
        np.testing.assert_allclose(result.positions[:, 6, 1], 0.0, atol=1e-15)
        scale = 0.125 / (0.125 + sunk)                       # about the ankle, the paper's formula
        np.testing.assert_allclose(result.positions[:, 6, 2], 0.125 * scale, rtol=1e-15)
    else:
        np.testing.assert_array_equal(result.positions, pushed)


def test_a_root_ankle_within_the_tolerance_keeps_the_papers_scale():
    # The ankle is the root and the support joint; it sank 5e-10 (within the 1e-9
    # rounding tolerance: no lift). The toe is pushed 1.5 under it, below a floor given
    # at -1: it is shrunk about the ankle by (h(ankle) - ground) / (h(ankle) - h(toe))
    # and lands exactly on the floor.
    parents = np.array([-1, 0, 0])
    rest = np.array([(0.0, 0.0, 0.0), (0.0, 0.03, 0.1), (0.0, 0.9, 0.0)])
    original = np.repeat(rest[None], 4, axis=0)
    pushed = original.copy()
    pushed[:, 0, 1] = -5e-10
    pushed[:, 1] = (0.0, -1.5, 0.1)
    result = apply_ground_constraint(pushed, original, ((0, 1),), parents, frame_time=DT,
                                     ground=-1.0, lower_body=True)
    np.testing.assert_array_equal(result.lift, 0.0)
    scale = (1.0 - 5e-10) / (1.5 - 5e-10)
    np.testing.assert_allclose(result.positions[:, 1, 1], -1.0, rtol=0, atol=1e-13)
    np.testing.assert_allclose(result.positions[:, 1, 2], 0.1 * scale, rtol=1e-14)
    np.testing.assert_array_equal(result.positions[:, [0, 2]], pushed[:, [0, 2]])
    assert not result.support_missed.any()


@pytest.mark.parametrize("gap, corrected", [(1.8e-12, True), (1.4e-12, False)])
def test_a_frame_moved_by_a_few_picometres_counts_from_a_figure_under_2_units_tall(gap, corrected):
    # A tail's root (0, the skeleton's root) pushed down to `gap` above the floor, the
    # rest of the figure raised 1 cm. Lowering the body 1 cm to put the toe back would
    # put the tail's root, which has nothing to shrink about, under the floor, which
    # wins: the body ends `gap` lower than it was given. The largest coordinate is the
    # head's 1.61, so a frame counts as corrected beyond 1.61e-12.
    #   0 tail root -> 1 hips -> 3 knee -> 4 ankle -> 5 toe, 1 -> 6 head;  0 -> 2 tail tip
    parents = np.array([-1, 0, 0, 1, 3, 4, 1])
    rest = np.array([(0.0, 0.3, -0.2), (0.0, 1.0, 0.0), (0.0, 0.3, -0.5), (0.0, 0.5, 0.0),
                     (0.0, 0.08, 0.0), (0.0, 0.0, 0.12), (0.0, 1.6, 0.0)])
    original = np.repeat(rest[None], 3, axis=0)
    pushed = original.copy()
    pushed[..., 1] += 0.01
    pushed[:, 0, 1] = gap
    result = apply_ground_constraint(pushed, original, ((4, 5),), parents, frame_time=DT, lower_body=True)
    assert result.ground == 0.0
    np.testing.assert_allclose(result.lift, -gap, rtol=1e-3)
    np.testing.assert_allclose(result.positions[:, 0, 1], 0.0, rtol=0, atol=1e-17)
    assert result.support_missed.all()
    np.testing.assert_array_equal(result.corrected, corrected)
