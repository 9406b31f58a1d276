"""The ground constraint against oracles of its own: the support detection
against a frame-by-frame implementation written here from the module's rules
(speed by central differences, resting height, strict and loose thresholds
with a hysteresis state machine, short gaps then short phases removed away
from the clip's ends, the lower point as support joint), and the correction
loop on small chains whose answer is worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from adaptation.figures import FEET, PARENTS, standing, stretch
from workbench.adaptation.ground import apply_ground_constraint, foot_points, helper_points, support_phases
from workbench.motion.bodymap import BodyMap, Segment

# ---------------------------------------------------------------- a second support detection


def _speeds(track, frame_time):
    """(F, ...) speed of (F, ..., 3) points: central differences inside, one-sided at the ends."""
    n = len(track)
    velocity = np.empty_like(track)
    for t in range(n):
        if t == 0:
            velocity[t] = (track[1] - track[0]) / frame_time
        elif t == n - 1:
            velocity[t] = (track[-1] - track[-2]) / frame_time
        else:
            velocity[t] = (track[t + 1] - track[t - 1]) / (2 * frame_time)
    return np.sqrt((velocity ** 2).sum(axis=-1))


def _runs_of(column, value):
    """[start, stop) of each run of ``value`` in a list of bools."""
    runs, start = [], None
    for t, v in enumerate(list(column) + [not value]):
        if v == value and start is None:
            start = t
        elif v != value and start is not None:
            runs.append((start, t))
            start = None
    return runs


def _drop_short(column, value, min_frames):
    column = list(column)
    if min_frames <= 1:
        return column
    for start, stop in _runs_of(column, value):
        if stop - start < min_frames and start > 0 and stop < len(column):
            column[start:stop] = [not value] * (stop - start)
    return column


def reference_support(original, feet, unit_scale, frame_time, height_threshold=0.04,
                      speed_threshold=0.15, hysteresis=1.5, min_duration=0.1, up_axis=1):
    """(support (F, K), joint (F, K), contact (F, K, 2), rest (K, 2) file units), frame by frame."""
    n = len(original)
    k_feet = len(feet)
    support = np.zeros((n, k_feet), dtype=bool)
    joint = np.full((n, k_feet), -1)
    contact = np.zeros((n, k_feet, 2), dtype=bool)
    rest = np.zeros((k_feet, 2))
    min_frames = int(round(min_duration / frame_time))
    for k, pair in enumerate(feet):
        for c, point in enumerate(pair):
            track = original[:, point] * unit_scale
            height = track[:, up_axis]
            speed = _speeds(track, frame_time)
            slow = [h for h, s in zip(height, speed) if s < speed_threshold]
            rest[k, c] = np.percentile(slow if len(slow) >= 3 else height, 5)
            on = False
            for t in range(n):
                above = height[t] - rest[k, c]
                strict = above < height_threshold and speed[t] < speed_threshold
                loose = above < height_threshold * hysteresis and speed[t] < speed_threshold * hysteresis
                if strict:
                    on = True
                elif not loose:
                    on = False
                contact[t, k, c] = on
        column = [bool(contact[t, k].any()) for t in range(n)]
        column = _drop_short(column, False, min_frames)
        column = _drop_short(column, True, min_frames)
        support[:, k] = column
        for t in range(n):
            if column[t]:
                ankle, toe = pair
                lower = ankle if original[t, ankle, up_axis] <= original[t, toe, up_axis] else toe
                joint[t, k] = lower
    return support, joint, contact, rest / unit_scale


def _walking_feet(rng, n, n_feet):
    """(F, 2 * n_feet + 1, 3) a root and feet of two points that rest, rise, slide and hover
    near the thresholds, in metres."""
    positions = np.zeros((n, 2 * n_feet + 1, 3))
    positions[:, 0, 1] = 1.0
    t = np.arange(n)
    for k in range(n_feet):
        # a height made of rests (0), steps (up to 0.2) and hovering near 4-6 cm
        height = np.zeros(n)
        cursor = 0
        while cursor < n:
            length = min(int(rng.integers(1, 12)), n - cursor)
            kind = rng.integers(0, 4)
            segment = slice(cursor, cursor + length)
            if kind == 1:
                height[segment] = rng.uniform(0.05, 0.2) * np.sin(np.linspace(0, np.pi, length + 2)[1:-1])
            elif kind == 2:
                height[segment] = rng.uniform(0.03, 0.07)
            elif kind == 3:
                height[segment] = rng.uniform(0.0, 0.02)
            cursor += length
        drift = np.cumsum(rng.choice([0.0, 0.0, 0.003, 0.01], size=n))
        # the ankle above the toe, except where the toe is raised 7 cm (on the heel)
        toe_up = np.where(rng.random(n) < 0.25, 0.07, 0.0)
        for c, lift in enumerate((0.08, 0.03 + toe_up)):
            point = 1 + 2 * k + c
            positions[:, point, 0] = 0.2 * k
            positions[:, point, 1] = lift + height + rng.normal(0, 0.002, n) * (c + 1)
            positions[:, point, 2] = drift + 0.12 * c + 0.001 * np.sin(t * (k + 1))
    return positions


@pytest.mark.parametrize("seed", range(12))
def test_support_phases_match_a_frame_by_frame_detection(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(8, 90))
    n_feet = int(rng.integers(1, 3))
    positions = _walking_feet(rng, n, n_feet)
    unit_scale = [1.0, 0.01, 0.0254 / 0.45][seed % 3]
    positions /= unit_scale
    feet = tuple((1 + 2 * k, 2 + 2 * k) for k in range(n_feet))
    frame_time = [1 / 30, 1 / 60, 1 / 120, 1 / 24][seed % 4]
    options = dict(height_threshold=float(rng.uniform(0.02, 0.06)),
                   speed_threshold=float(rng.uniform(0.1, 0.4)),
                   hysteresis=float(rng.choice([1.0, 1.3, 1.5, 2.0])),
                   min_duration=float(rng.choice([0.0, 0.05, 0.1, 0.2])))
    phases = support_phases(positions, feet, unit_scale, frame_time, **options)
    support, joint, contact, rest = reference_support(positions, feet, unit_scale, frame_time, **options)
    np.testing.assert_allclose(phases.rest_heights, rest, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(phases.contact, contact)
    np.testing.assert_array_equal(phases.support, support)
    np.testing.assert_array_equal(phases.joint, joint)
    assert phases.feet == feet


def test_the_reference_sees_flicker_gaps_and_short_phases():
    # The random clips above are only a check if they hold what the rules act on:
    # strict-only and loose-only frames, gaps and phases removed, and ends kept.
    seen = dict(hysteresis=0, removed=0)
    for seed in range(12):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(8, 90))
        n_feet = int(rng.integers(1, 3))
        positions = _walking_feet(rng, n, n_feet)
        feet = tuple((1 + 2 * k, 2 + 2 * k) for k in range(n_feet))
        plain = reference_support(positions, feet, 1.0, 1 / 120, hysteresis=1.0, min_duration=0.0)
        loose = reference_support(positions, feet, 1.0, 1 / 120, hysteresis=1.5, min_duration=0.0)
        kept = reference_support(positions, feet, 1.0, 1 / 120, hysteresis=1.5, min_duration=0.1)
        seen["hysteresis"] += int((plain[2] != loose[2]).sum())
        seen["removed"] += int((loose[0] != kept[0]).sum())
    assert seen["hysteresis"] > 10 and seen["removed"] > 20, seen


def test_three_slow_frames_are_enough_for_a_resting_height():
    # The toe is slow in exactly 3 frames, at 0.10; it sweeps fast (1.2 m/s) through
    # 0.02-0.40 elsewhere: its rest is the 5th percentile of those 3 frames.
    n = 12
    positions = np.zeros((n, 3, 3))
    positions[:, 0, 1] = 1.0
    positions[:, 1, 1] = 0.5
    positions[:, 2, 1] = np.r_[0.02, 0.06, 0.10, 0.10, 0.10, 0.10, 0.10, 0.14, 0.40, 0.30, 0.20, 0.25]
    positions[:, 2, 0] = np.r_[0, 1, 2, 2, 2, 2, 2, 3, 4, 5, 6, 7] * 0.04
    phases = support_phases(positions, ((1, 2),), 1.0, 1 / 30)
    # slow (central differences under 0.15 m/s) only in frames 3, 4 and 5
    assert phases.rest_heights[0, 1] == pytest.approx(0.10)
    positions[6, 2] = (0.12, 0.10, 0.0)                         # now slow in frames 3-4 only
    phases = support_phases(positions, ((1, 2),), 1.0, 1 / 30)
    assert phases.rest_heights[0, 1] == pytest.approx(np.percentile(positions[:, 2, 1], 5))


# ---------------------------------------------------------------- the correction, by hand

# A hip, one leg and one arm, in metres (Y up):
#   0 hips -> 1 knee -> 2 ankle -> 3 toe;  0 hips -> 4 shoulder -> 5 hand
LEG_PARENTS = np.array([-1, 0, 1, 2, 0, 4])
LEG_FEET = ((2, 3),)
LEG_REST = np.array([(0.0, 1.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.08, 0.0), (0.0, 0.03, 0.12),
                     (0.2, 1.4, 0.0), (0.2, 0.9, 0.0)])
DT = 1.0 / 30.0


def _leg(n):
    return np.repeat(LEG_REST[None], n, axis=0).copy()


def _raised(positions, dy):
    """A copy of (F, P, 3) positions moved up by dy (a scalar or (F,))."""
    out = np.array(positions, dtype=float)
    out[..., 1] += np.broadcast_to(dy, out.shape[:1])[:, None]
    return out


@pytest.mark.parametrize("ground, expected, lift", [
    # s = 0.03 / 0.05 = 0.6: ankle (0, 0.188, 0.03), toe (0, 0.218, 0.072) before the lift
    (0.0, [(0.0, 0.812, 0.0), (0.0, 0.312, 0.0), (0.0, 0.0, 0.03), (0.0, 0.03, 0.072),
           (0.2, 1.212, 0.0), (0.2, 0.712, 0.0)], 0.03 - 0.218),
    # s = (0.03 - 0.01) / 0.05 = 0.4: ankle (0, 0.292, 0.02), toe (0, 0.312, 0.048)
    (0.01, [(0.0, 0.718, 0.0), (0.0, 0.218, 0.0), (0.0, 0.01, 0.02), (0.0, 0.03, 0.048),
            (0.2, 1.118, 0.0), (0.2, 0.618, 0.0)], 0.03 - 0.312),
])
def test_a_shrink_that_holds_the_support_toe_lands_the_ankle_after_the_lift(ground, expected, lift):
    # The ankle pushed under the floor and under its own toe, which stays at 3 cm. The
    # branch below the knee is shrunk about the knee by s = (h0(toe) - ground) /
    # (h(toe) - h(ankle)), then the body lifted so the toe is back at 3 cm: the ankle
    # ends on the floor.
    original = _leg(5)
    pushed = original.copy()
    pushed[:, 2] = (0.0, -0.02, 0.05)
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=ground)
    assert result.case == "lower_body"
    np.testing.assert_allclose(result.positions, np.repeat(np.array(expected)[None], 5, axis=0), atol=1e-12)
    np.testing.assert_allclose(result.lift, lift, atol=1e-12)
    assert not result.support_missed.any()


def test_a_leg_under_the_floor_in_flight_is_shrunk_about_the_hips():
    # The foot stands in frames 0-3 and swings (30 cm up, 3 m/s) in 4-9; in frame 7 the
    # leg is pushed under the floor (3 cm, the toes' rest): no support there to keep,
    # so knee, ankle and toe are scaled about the hips by (1 - 0.03) / (1 + 0.25).
    original = _leg(10)
    original[5:, 2:4, 1] += 0.3
    original[5:, 2:4, 2] += 0.1 * np.arange(1, 6)[:, None]
    pushed = original.copy()
    leg = np.array([(0.0, -0.05, 0.2), (0.0, -0.2, 0.3), (0.0, -0.25, 0.4)])
    pushed[7, 1:4] = leg
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT)
    assert result.support[:4, 0].all() and not result.support[4:, 0].any()
    assert result.case == "lower_body" and result.ground == pytest.approx(0.03)
    expected = pushed.copy()
    expected[7, 1:4] = np.array([0.0, 1.0, 0.0]) + 0.97 / 1.25 * (leg - [0.0, 1.0, 0.0])
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)


def test_an_arm_under_the_floor_is_shrunk_by_the_papers_scale_after_the_lift():
    # The shin stretched 5 cm (ankle and toe 5 cm lower) and the hand pushed to
    # (0.2, -0.1, 0.3): the body is lifted 5 cm (toe back at 3 cm), which leaves the
    # hand 5 cm under the floor; the arm is shrunk about the shoulder (1.45 after the
    # lift) by 1.45 / (1.45 + 0.05): the hand ends at (0.2, 0, 0.29).
    original = _leg(4)
    pushed = original.copy()
    pushed[:, 2:4, 1] -= 0.05
    pushed[:, 5] = (0.2, -0.1, 0.3)
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0)
    expected = pushed.copy()
    expected[..., 1] += 0.05
    expected[:, 5] = (0.2, 0.0, 0.29)
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)
    np.testing.assert_allclose(result.lift, 0.05, atol=1e-12)


def test_a_lift_alone_moves_every_point_by_exactly_the_lift():
    # Nothing to shrink: the result is the pushed clip plus the lift, to the last bit,
    # and the lift is how far the toe sank (5 cm, 2 cm, 7 cm in turn).
    original = _leg(6)
    pushed = original.copy()
    sink = np.array([0.05, 0.02, 0.07, 0.05, 0.02, 0.07])
    pushed[:, 1:4, 1] -= sink[:, None]
    pushed[:, 1:4, 2] += 0.1
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT)
    np.testing.assert_allclose(result.lift, sink, atol=1e-12)
    np.testing.assert_array_equal(result.positions, _raised(pushed, result.lift))


def test_a_lift_within_rounding_is_dropped():
    # A figure under 1 m tall (the tolerance is 1e-9 of max(1 m, its height range)):
    # the toe rests at 1e-9 and is pushed to 0, a sink of exactly the tolerance: no
    # lift. Twice that is lifted.
    original = _leg(3)
    original[:, :, 1] = [0.9, 0.5, 0.05, 1e-9, 0.95, 0.6]
    for toe, lift in ((0.0, 0.0), (-1e-9, 2e-9)):
        pushed = original.copy()
        pushed[:, 3, 1] = toe
        result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                         ground=-1.0, lower_body=True)
        np.testing.assert_array_equal(result.lift, lift)
    # Heights from 0 to 2 m: the tolerance is 2e-9.
    original[:, :, 1] = [1.5, 0.75, 0.25, 0.0, 2.0, 1.0]
    for toe, lift in ((-2e-9, 0.0), (-4e-9, 4e-9)):
        pushed = original.copy()
        pushed[:, 3, 1] = toe
        result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                         ground=-1.0, lower_body=True)
        np.testing.assert_array_equal(result.lift, lift)


def test_frames_without_support_take_the_lift_interpolated_between_support_frames():
    # The foot swings (high and fast) in frames 0-4 and 12-17 and stands elsewhere;
    # in each frame the shin is stretched so the toe sinks by d(t). Support frames are
    # lifted by d(t); the others by d linearly interpolated between the nearest
    # support frames before and after (held at the clip's ends).
    n = 30
    original = _leg(n)
    swing = np.zeros(n)
    swing[0:5] = [0.3, 0.25, 0.2, 0.15, 0.1]
    swing[12:18] = [0.1, 0.2, 0.3, 0.3, 0.2, 0.1]
    original[:, 2:4, 1] += swing[:, None]
    original[:, 2:4, 2] += 2 * swing[:, None]
    sink = 0.01 * (np.arange(n) % 7) + 0.005
    pushed = original.copy()
    pushed[:, 2:4, 1] -= sink[:, None]
    support = reference_support(original, LEG_FEET, 1.0, DT)[0][:, 0]
    assert not support[:5].any() and support[6:11].all() and not support[13:17].any() and support[19:].all()
    frames = np.flatnonzero(support)
    expected = np.empty(n)
    for t in range(n):
        before, after = frames[frames <= t], frames[frames >= t]
        if not before.size or not after.size:
            expected[t] = sink[after[0] if after.size else before[-1]]
        elif before[-1] == after[0]:
            expected[t] = sink[t]
        else:
            p, q = before[-1], after[0]
            expected[t] = sink[p] + (sink[q] - sink[p]) * (t - p) / (q - p)
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT)
    np.testing.assert_array_equal(result.support[:, 0], support)
    np.testing.assert_allclose(result.lift, expected, atol=1e-12)


# Two short legs:  0 hips -> 1 left knee -> 2 left ankle -> 3 left toe;
#                  0 hips -> 4 right knee -> 5 right ankle -> 6 right toe
LEGS_PARENTS = np.array([-1, 0, 1, 2, 0, 4, 5])
LEGS_FEET = ((2, 3), (5, 6))
LEGS_REST = np.array([(0.0, 1.0, 0.0), (0.1, 0.5, 0.0), (0.1, 0.08, 0.0), (0.1, 0.03, 0.12),
                      (-0.1, 0.5, 0.0), (-0.1, 0.08, 0.0), (-0.1, 0.03, 0.12)])


@pytest.mark.parametrize("n_frames", [1, 5])
def test_the_foot_that_sank_less_sets_the_lift_and_the_other_is_shrunk_to_its_height(n_frames):
    # Left foot 2 cm lower, right foot 6 cm lower (both in support), the floor given at
    # 0 (under the toes): the body is lifted 2 cm; the right toe, still 4 cm too low (at
    # -1 cm), is brought to its own 3 cm (not to the floor) by shrinking
    # the branch below the right ankle (at 4 cm after the lift, the first point above
    # 3 cm) by (0.04 - 0.03) / (0.04 + 0.01) = 0.2: the toe ends at
    # ankle + 0.2 (toe - ankle) = (-0.1, 0.01, 0.024) + the lift.
    original = np.repeat(LEGS_REST[None], n_frames, axis=0)
    pushed = original.copy()
    pushed[:, 2:4, 1] -= 0.02
    pushed[:, 5:7, 1] -= 0.06
    result = apply_ground_constraint(pushed, original, LEGS_FEET, LEGS_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0)
    assert result.support.all()
    expected = pushed.copy()
    expected[:, 6] = (-0.1, 0.01, 0.024)
    expected[..., 1] += 0.02
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)
    np.testing.assert_allclose(result.lift, 0.02, atol=1e-12)
    assert not result.support_missed.any()


@pytest.mark.parametrize("pushed_leg, s", [
    # the knee exactly on the floor is not above it: the hips are J_above
    ([(0.0, 0.0, 0.2), (0.0, -0.3, 0.3), (0.0, -0.35, 0.4)], 1.0 / 1.35),
    # the ankle lowest (the toe raised), the knee under too: J_above the hips again
    ([(0.0, -0.1, 0.2), (0.0, -0.4, 0.3), (0.0, -0.2, 0.4)], 1.0 / 1.4),
])
def test_a_leg_under_the_floor_is_shrunk_about_the_hips(pushed_leg, s):
    # Shrink only (lower_body=False), floor at 0, 100 frames: knee, ankle and toe move
    # to hips + s (p - hips) with s = h(hips) / (h(hips) - h(lowest)); the arm stays.
    original = _leg(100)
    pushed = original.copy()
    pushed[:, 1:4] = pushed_leg
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0, lower_body=False)
    hips = np.array([0.0, 1.0, 0.0])
    expected = pushed.copy()
    expected[:, 1:4] = hips + s * (np.array(pushed_leg) - hips)
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)
    assert not result.lift.any()
    assert not result.support_missed.any()        # no support is kept without a lift


def test_a_point_just_below_a_branching_joint_shrinks_only_its_own_branch():
    # The shoulder pushed 0.2 under the floor, the hand above it: J_above is the
    # hips (which also carry the leg); only the shoulder and the hand are scaled,
    # by 1 / 1.2.
    original = _leg(3)
    pushed = original.copy()
    pushed[:, 4] = (0.2, -0.2, 0.0)
    pushed[:, 5] = (0.2, 0.5, 0.0)
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0, lower_body=False)
    expected = pushed.copy()
    expected[:, 4] = (0.2 / 1.2, 0.0, 0.0)
    expected[:, 5] = (0.2 / 1.2, 1.0 - 0.5 / 1.2, 0.0)
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)


def test_one_frame_of_a_hand_under_the_floor():
    # Only frame 4: the hand at (0.2, -0.1, 0.3) is shrunk about the shoulder by
    # 1.4 / 1.5, to (0.2, 0, 0.28); every other frame is untouched.
    original = _leg(10)
    pushed = original.copy()
    pushed[4, 5] = (0.2, -0.1, 0.3)
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0)
    expected = pushed.copy()
    expected[4, 5] = (0.2, 0.0, 0.28)
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)
    assert result.frames_corrected == 1


@pytest.mark.parametrize("lower_body, lift", [(False, 1.97), (True, 0.02 + 1.97)])
def test_a_ground_above_the_head_lifts_the_whole_frame(lower_body, lift):
    # With the floor given at 2 m no joint is above it: each frame is lifted until
    # its lowest point (the toe, at 3 cm after the support lift) is on it.
    original = _leg(4)
    pushed = original.copy()
    pushed[:, 2:4, 1] -= 0.02 if lower_body else 0.0
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=2.0, lower_body=lower_body)
    np.testing.assert_allclose(result.positions, _raised(pushed, lift), atol=1e-12)
    np.testing.assert_allclose(result.lift, lift, atol=1e-12)
    assert result.support_missed.all() == lower_body


def test_a_point_within_the_tolerance_under_the_ground_is_left_alone():
    # A figure under 1 m tall: the tolerance is 1e-9. A hand exactly 1e-9 under the
    # floor is on it; 2e-9 under is put on it.
    original = _leg(3)
    original[:, :, 1] = [0.9, 0.5, 0.05, 0.02, 0.95, 0.6]
    pushed = original.copy()
    pushed[:, 5, 1] = -1e-9
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0, lower_body=False)
    np.testing.assert_array_equal(result.positions, pushed)
    pushed[:, 5, 1] = -2e-9
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.0, lower_body=False)
    np.testing.assert_allclose(result.positions[:, 5, 1], 0.0, atol=1e-15)


# 0 ankle (the root, lower than its toe: the support joint), 1 toe, 2 hip, 3 head
ROOT_FOOT = (np.array([-1, 0, 0, 2]), ((0, 1),),
             np.array([(0.0, 0.03, 0.0), (0.0, 0.05, 0.1), (0.0, 0.9, 0.0), (0.0, 1.6, 0.0)]), [0])


@pytest.mark.parametrize("parents, feet, rest, sunk, n_frames", [
    ROOT_FOOT + (6,),                                 # a foot whose ankle is the root
    (LEG_PARENTS, LEG_FEET, LEG_REST, [2, 3], 1),     # a single frame: the shin stretched
])
def test_a_support_joint_pushed_down_is_lifted_back(parents, feet, rest, sunk, n_frames):
    # The support joint 2 cm lower, the floor at 0 (nothing under it): the body is
    # lifted 2 cm, nothing shrunk.
    original = np.repeat(rest[None], n_frames, axis=0)
    pushed = original.copy()
    pushed[:, sunk, 1] -= 0.02
    result = apply_ground_constraint(pushed, original, feet, parents, 1.0, frame_time=DT, ground=0.0)
    assert (result.support_joint[:, 0] == sunk[-1]).all()
    np.testing.assert_allclose(result.positions, _raised(pushed, 0.02), atol=1e-12)
    assert result.lowest_before == pytest.approx(0.01) and result.lowest_after == pytest.approx(0.03)


def test_a_given_ground_above_the_support_toe_wins():
    # The floor given at 5 cm, above the toe's 3 cm: the toe cannot keep its height;
    # the result is finite, nothing is under the floor and the frames are reported.
    original = _leg(4)
    pushed = original.copy()
    pushed[:, 2:4, 1] -= 0.02
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 1.0, frame_time=DT,
                                     ground=0.05)
    assert np.isfinite(result.positions).all()
    assert result.positions[..., 1].min() >= 0.05 - 1e-9
    assert result.support_missed.all()


def test_a_still_helper_root_above_the_floor_is_never_an_anchor():
    # 0 a still reference point 2 m up (a helper: one child, never moves), 1 hips
    # (two children), 2 knee, 3 ankle, 4 toe, 5 hand. The floor given at 1.5 m: no
    # body point is above it, so each frame is lifted by 1.5 - 0.03, the helper with it.
    parents = np.array([-1, 0, 1, 2, 3, 1])
    rest = np.array([(0.0, 2.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.08, 0.0),
                     (0.0, 0.03, 0.12), (0.2, 0.9, 0.0)])
    original = np.repeat(rest[None], 3, axis=0)
    result = apply_ground_constraint(original, None, ((3, 4),), parents, 1.0, frame_time=DT,
                                     ground=1.5, lower_body=False)
    assert result.helpers == (0,)
    np.testing.assert_allclose(result.positions, _raised(original, 1.47), atol=1e-12)


def test_a_helper_may_move_by_the_tolerance():
    # A root that moves by exactly 1e-9 is still; 2e-9 is motion.
    parents = np.array([-1, 0, 1, 1])
    original = np.zeros((2, 4, 3))
    original[:, 2, 1] = [0.0, 1.0]
    original[1, 0, 0] = 1e-9
    assert helper_points(parents, original) == (0,)
    original[1, 0, 0] = 2e-9
    assert helper_points(parents, original) == ()


def test_foot_points_need_both_foot_segments():
    with pytest.raises(ValueError, match=r"^body map has no 'left_foot' segment; pass the feet as "
                                         r"\(ankle, toe\) pairs$"):
        foot_points(object())
    body = BodyMap(segments={"left_foot": Segment("left_foot", 11, 12)}, groups={})
    with pytest.raises(ValueError, match=r"^body map has no 'right_foot' segment"):
        foot_points(body)


def test_a_foot_shrunk_after_a_frame_was_raised_stays_finite():
    # Found by a random search: the floor given at 0.46 m, the left hip and ankle and the
    # right foot pushed far under it. Frames raised because nothing could be shrunk
    # used to leave the right foot above the level it was shrunk to: a collapsed branch
    # then divided by zero and the clip came back as NaN.
    original = standing(1)
    pushed = original.copy()
    pushed[0, 9] = (0.45, 1.02, 0.03)
    pushed[0, 11] = (-0.13, -0.27, -0.09)
    pushed[0, 4:6, 1] = (1.07, 0.69)
    pushed[0, 15] = (-0.1, -0.2, 0.0)
    pushed[0, 16] = (-0.1, -0.28, 0.2)
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT, ground=0.46)
    assert np.isfinite(result.positions).all()
    assert result.positions[..., 1].min() >= 0.46 - 1e-9
    assert result.support_missed.all()


# ---------------------------------------------------------------- parameters, defaults, errors

@pytest.mark.parametrize("options", [
    {},                                                  # the documented defaults
    dict(height_threshold=0.02, speed_threshold=0.3, hysteresis=1.0, min_duration=0.05),
])
def test_thresholds_reach_the_support_detection(options):
    # At 120 frames per second (0.1 s is 12 frames), against the frame-by-frame
    # detection with the defaults written out: height 4 cm, speed 15 cm/s, hysteresis
    # 1.5, 0.1 s.
    rng = np.random.default_rng(5)
    positions = _walking_feet(rng, 150, 2)
    feet = ((1, 2), (3, 4))
    parents = np.array([-1, 0, 1, 0, 3])
    defaults = dict(height_threshold=0.04, speed_threshold=0.15, hysteresis=1.5, min_duration=0.1)
    expected = reference_support(positions, feet, 1.0, 1 / 120, **{**defaults, **options})
    for name in options:   # each option changes the support of this clip on its own
        alone = reference_support(positions, feet, 1.0, 1 / 120, **{**defaults, **options, name: defaults[name]})
        assert (alone[0] != expected[0]).any(), name
    phases = support_phases(positions, feet, 1.0, 1 / 120, **options)
    np.testing.assert_array_equal(phases.support, expected[0])
    result = apply_ground_constraint(positions, None, feet, parents, frame_time=1 / 120, **options)
    np.testing.assert_array_equal(result.support, expected[0])
    np.testing.assert_array_equal(result.phases.support, expected[0])
    np.testing.assert_array_equal(result.support_joint, expected[1])
    assert result.feet == feet and result.unit_scale == 1.0
    assert result.summary()["ground_m"] == pytest.approx(result.ground)


def test_two_frames_have_speeds():
    # Two frames 10 cm apart at 30 fps: 3 m/s, not support; the same two frames still are.
    positions = np.zeros((2, 3, 3))
    positions[:, 0, 1] = 1.0
    positions[1, 1:, 2] = 0.1
    assert not support_phases(positions, ((1, 2),), 1.0, DT).support.any()
    positions[1, 1:, 2] = 0.0
    assert support_phases(positions, ((1, 2),), 1.0, DT).support.all()


def test_an_ankle_level_with_its_toe_is_the_support_joint():
    positions = np.zeros((4, 3, 3))
    positions[:, 0, 1] = 1.0
    positions[:, 1:, 1] = 0.05
    assert (support_phases(positions, ((1, 2),), 1.0, DT).joint == 1).all()


@pytest.mark.parametrize("pattern, expected", [
    # min_duration of 2 frames: a 1-frame gap is filled and a 1-frame touch removed,
    # except at the clip's ends; 2-frame runs stay.
    ("1111011110000100001", "1111111110000000001"),
    ("0111100111", "0111100111"),
    ("1011110110", "1111111110"),
    ("0100000100", "0000000000"),
])
def test_runs_shorter_than_the_minimum_duration(pattern, expected):
    support = np.array([c == "1" for c in pattern])
    positions = np.zeros((len(pattern), 3, 3))
    positions[:, 0, 1] = 1.0
    positions[:, 1:, 1] = np.where(support, 0.0, 0.3)[:, None]
    phases = support_phases(positions, ((1, 2),), 1.0, 0.01, speed_threshold=1e9, min_duration=0.02)
    assert "".join("1" if s else "0" for s in phases.support[:, 0]) == expected


def test_hysteresis_holds_a_contact_that_starts_strict_in_the_first_frame():
    # Heights 1, 6.5, 6.5, 6.5, 12 cm over a rest of 2.1 cm (the 5th percentile): strict
    # (under 4 cm above rest) only in frame 0, loose (under 6 cm) until frame 3.
    positions = np.zeros((5, 3, 3))
    positions[:, 0, 1] = 1.0
    positions[:, 1:, 1] = np.array([0.01, 0.065, 0.065, 0.065, 0.12])[:, None]
    phases = support_phases(positions, ((1, 2),), 1.0, DT, speed_threshold=1e9, min_duration=0.0)
    np.testing.assert_array_equal(phases.contact[:, 0, 0], [True, True, True, True, False])
    # a loose run that no strict frame started is not contact: 1, 10, 5.5, 5.5, 1 cm
    positions[:, 1:, 1] = np.array([0.01, 0.10, 0.055, 0.055, 0.01])[:, None]
    phases = support_phases(positions, ((1, 2),), 1.0, DT, speed_threshold=1e9, min_duration=0.0)
    np.testing.assert_array_equal(phases.contact[:, 0, 0], [True, False, False, False, True])


@pytest.mark.parametrize("kwargs, message", [
    (dict(unit_scale=0.0), r"^unit_scale \(0.0\) and frame_time \(0.03333333333333333\) must be positive$"),
    (dict(frame_time=0.0), r"^unit_scale \(1.0\) and frame_time \(0.0\) must be positive$"),
    (dict(unit_scale=-1.0, frame_time=1.0), r"^unit_scale \(-1.0\) and frame_time \(1.0\) must be positive$"),
    (dict(hysteresis=0.9), r"^hysteresis must be >= 1, got 0.9$"),
])
def test_support_detection_refuses_bad_parameters(kwargs, message):
    args = dict(unit_scale=1.0, frame_time=DT)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        support_phases(_leg(4), LEG_FEET, **args)


def test_errors_name_the_original_and_the_feet():
    with pytest.raises(ValueError, match=r"^original must have shape \(F, P, 3\) with F >= 1"):
        support_phases(np.zeros((0, 6, 3)), LEG_FEET, 1.0, DT)
    with pytest.raises(ValueError, match=r"^original has shape \(5, 6, 3\), expected \(4, 6, 3\)$"):
        apply_ground_constraint(_leg(4), _leg(5), LEG_FEET, LEG_PARENTS, frame_time=DT)
    with pytest.raises(ValueError, match=r"^feet are required: a BodyMap or a sequence of \(ankle, toe\) "
                                         r"point indices$"):
        apply_ground_constraint(_leg(4), None, None, LEG_PARENTS, frame_time=DT)
    with pytest.raises(ValueError, match=r"^at least one foot is needed$"):
        apply_ground_constraint(_leg(4), None, (), LEG_PARENTS, frame_time=DT)
    with pytest.raises(ValueError, match=r"^feet\[0\] point index 6 out of range for 6 points$"):
        apply_ground_constraint(_leg(4), None, ((2, 6),), LEG_PARENTS, frame_time=DT)
    with pytest.raises(ValueError, match=r"^parents are required: a Skeleton or an array of shape \(P,\)$"):
        apply_ground_constraint(_leg(4), None, LEG_FEET, None, frame_time=DT)


def test_a_foot_moved_by_exactly_the_tolerance_is_not_exaggerated():
    # 1e-4 m is the default moved_tolerance: a foot moved by it is still; more is moved.
    original = _leg(3)
    for shift, case in ((1e-4, "upper_body"), (2e-4, "lower_body")):
        pushed = original.copy()
        pushed[:, 2, 0] = shift
        assert apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, frame_time=DT).case == case


def test_penetration_is_counted_beyond_a_millimetre_not_at_it():
    original = _leg(3)
    pushed = original.copy()
    pushed[0, 5, 1] = -0.001
    pushed[1, 5, 1] = -0.002
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, frame_time=DT, ground=0.0)
    assert result.penetrating_before == 1
    assert result.lowest_before == pytest.approx(-0.002)


def test_the_lowest_heights_are_measured_from_the_ground():
    # The figure standing on a floor given 1 cm under its toes, nothing to do.
    result = apply_ground_constraint(_leg(3), None, LEG_FEET, LEG_PARENTS, frame_time=DT, ground=0.02)
    assert result.lowest_before == pytest.approx(0.01) and result.lowest_after == pytest.approx(0.01)
    assert result.frames_corrected == 0


def test_a_root_ankle_under_a_given_ground_is_reported_missed():
    # The ankle (the root and the support joint) rests at 3 cm, the floor is given at
    # 4 cm: the ground wins, the body is lifted 1 cm and every frame is reported.
    parents, feet, rest, _ = ROOT_FOOT
    original = np.repeat(rest[None], 4, axis=0)
    result = apply_ground_constraint(original, None, feet, parents, 1.0, frame_time=DT, ground=0.04,
                                     lower_body=True)
    np.testing.assert_allclose(result.positions, _raised(original, 0.01), atol=1e-12)
    assert result.support_missed.all()
    assert result.summary()["support_frames_missed"] == 4


def test_a_support_joint_off_by_less_than_a_micrometre_is_not_missed():
    # In centimetres: the toe sinks 1e-7 cm (1e-9 m), within the lift's rounding
    # tolerance (1e-9 of the 137 cm height range): no lift, and 1e-9 m is not a miss.
    original = _leg(3) * 100
    pushed = original.copy()
    pushed[:, 3, 1] -= 1e-7
    result = apply_ground_constraint(pushed, original, LEG_FEET, LEG_PARENTS, 0.01, frame_time=DT,
                                     ground=-100.0, lower_body=True)
    assert not result.lift.any()
    assert not result.support_missed.any()


def test_a_second_foot_that_cannot_be_shrunk_lifts_the_body_once():
    # The right ankle is the root (0, toe 1); the body (2) carries the left leg, ankle 3
    # and toe 4, all standing on the floor. Everything but the left foot is pushed 10 cm
    # down: the left foot needs no lift, the right one 10 cm, and its chain has no joint
    # above its height to shrink about, so the body is lifted 10 cm (the right foot
    # back where it was, the left one 10 cm up, reported missed) -- once, not once per
    # round of the correction.
    parents = np.array([-1, 0, 0, 2, 3])
    rest = np.array([(0.0, 0.0, 0.0), (0.0, 0.03, 0.1), (0.0, 0.9, 0.0), (0.2, 0.0, 0.0), (0.2, 0.03, 0.1)])
    original = np.repeat(rest[None], 4, axis=0)
    pushed = original.copy()
    pushed[:, :3, 1] -= 0.1
    result = apply_ground_constraint(pushed, original, ((3, 4), (0, 1)), parents, frame_time=DT,
                                     lower_body=True)
    np.testing.assert_array_equal(result.support_joint, [[3, 0]] * 4)
    np.testing.assert_allclose(result.lift, 0.1, atol=1e-12)
    np.testing.assert_allclose(result.positions, _raised(pushed, 0.1), atol=1e-12)
    assert result.support_missed.all()


# The right ankle is the root (0, toe 1) standing on a 10 cm step; the body (2) carries
# the left leg: knee 3, ankle 4, toe 5 on the floor (0).
STEP_PARENTS = np.array([-1, 0, 0, 2, 3, 4])
STEP_FEET = ((4, 5), (0, 1))
STEP_REST = np.array([(0.0, 0.1, 0.0), (0.0, 0.13, 0.1), (0.0, 1.0, 0.0), (0.2, 0.5, 0.0),
                      (0.2, 0.08, 0.0), (0.2, 0.0, 0.12)])


def test_the_lift_to_a_foot_that_cannot_be_shrunk_adds_to_the_other_foots_lift():
    # The left foot 2 cm low, the rest 10 cm low: the lift is 2 cm for the left foot
    # and 8 cm more for the right one, which has nothing to shrink about: 10 cm.
    original = np.repeat(STEP_REST[None], 3, axis=0)
    pushed = original.copy()
    pushed[:, :4, 1] -= 0.1
    pushed[:, 4:, 1] -= 0.02
    result = apply_ground_constraint(pushed, original, STEP_FEET, STEP_PARENTS, frame_time=DT,
                                     lower_body=True)
    assert result.ground == 0.0
    np.testing.assert_allclose(result.lift, 0.1, atol=1e-12)
    np.testing.assert_allclose(result.positions, _raised(pushed, 0.1), atol=1e-12)
    assert result.support_missed.all()


def test_a_leg_shrunk_in_a_frame_lifted_to_the_other_foot_lands_on_the_floor():
    # The left ankle pushed to 15 cm under the floor, below its toe (the support joint,
    # left where it was); the rest 10 cm low. The right foot lifts the body 10 cm, which
    # leaves the left ankle 5 cm under: the shin is shrunk about the knee (at 0.5) by the
    # paper's s = 0.5 / 0.55, the ankle lands on the floor, the toe at 0.5 - 0.4 s, and
    # the lift stays 10 cm (the right foot's).
    original = np.repeat(STEP_REST[None], 3, axis=0)
    pushed = original.copy()
    pushed[:, :4, 1] -= 0.1
    pushed[:, 4] = (0.2, -0.15, 0.05)
    result = apply_ground_constraint(pushed, original, STEP_FEET, STEP_PARENTS, frame_time=DT,
                                     lower_body=True)
    s = 0.5 / 0.55
    expected = STEP_REST.copy()
    expected[4] = (0.2, 0.0, 0.05 * s)
    expected[5] = (0.2, 0.5 - 0.4 * s, 0.12 * s)
    np.testing.assert_allclose(result.lift, 0.1, atol=1e-12)
    np.testing.assert_allclose(result.positions, np.repeat(expected[None], 3, axis=0), atol=1e-12)
    assert result.support_missed.all()


def test_a_ground_given_above_both_toes_plants_them_on_it():
    # The stick figure's right leg stretched 30 % about its hip, the floor given 5 mm
    # above both toes (at 3 cm): the ground wins. The left toe sets the lift, 5 mm; the
    # right toe, 24.6 cm under its place, is brought onto the floor by shrinking its shin
    # and foot about the knee (lifted to 0.37) by s = (0.37 - 0.035) / (0.37 + 0.241).
    original = standing(3)
    pushed = stretch(original, PARENTS, 13, 1.3)
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, frame_time=DT, ground=0.035,
                                     lower_body=True)
    s = 0.335 / 0.611
    expected = _raised(pushed, 0.005)
    expected[:, 15] = (-0.1, 0.37 + s * (-0.176 - 0.37), 0.0)
    expected[:, 16] = (-0.1, 0.035, s * 0.156)
    np.testing.assert_allclose(result.lift, 0.005, atol=1e-12)
    np.testing.assert_allclose(result.positions, expected, atol=1e-12)
    assert result.support_missed.all()


def test_a_point_with_nothing_to_shrink_about_under_the_floor_lifts_past_the_other_foots_lift():
    # The step figure with a lone point (6, a root of its own, a prop at 0.5) pushed to
    # -0.3, the right foot and the body 10 cm low. The right foot lifts the body 10 cm,
    # which leaves the prop 20 cm under the floor; it has nothing to shrink about, so the
    # whole frame is lifted 30 cm: the prop on the floor, both feet above their places.
    parents = np.append(STEP_PARENTS, -1)
    rest = np.vstack([STEP_REST, (0.5, 0.5, 0.0)])
    original = np.repeat(rest[None], 3, axis=0)
    pushed = original.copy()
    pushed[:, :4, 1] -= 0.1
    pushed[:, 6, 1] = -0.3
    result = apply_ground_constraint(pushed, original, STEP_FEET, parents, frame_time=DT, lower_body=True)
    assert result.helpers == ()
    np.testing.assert_allclose(result.lift, 0.3, atol=1e-12)
    np.testing.assert_allclose(result.positions, _raised(pushed, 0.3), atol=1e-12)
    assert result.support_missed.all()
