"""Ground constraint: support phases, ground height, both correction cases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from adaptation.figures import (
    FEET, L_ARM, PARENTS, R_ARM, bump, clip_feet, limb_root, standing, stretch, subtree,
)
from conftest import real_bvh_clips
from workbench.adaptation.ground import (
    apply_ground_constraint,
    estimate_ground,
    foot_points,
    helper_points,
    support_phases,
)

CLIPS = real_bvh_clips()
MM = 0.001
DT = 1.0 / 30.0


def _checked_heights(result, up_axis=1):
    keep = np.setdiff1d(np.arange(result.positions.shape[1]), np.array(result.helpers, dtype=int))
    return result.positions[:, keep, up_axis] - result.ground


def _assert_support_kept(result, original, atol, up_axis=1, missed_at_most=0.0):
    """Support joints at their original height, except in the frames reported missed (a
    fraction of the support frames at most ``missed_at_most``)."""
    missed = result.support_missed
    in_support = (result.support_joint >= 0).any(axis=1)
    assert missed.sum() <= missed_at_most * in_support.sum()
    assert not (missed & ~in_support).any()
    frames, feet = np.nonzero((result.support_joint >= 0) & ~missed[:, None])
    joints = result.support_joint[frames, feet]
    np.testing.assert_allclose(result.positions[frames, joints, up_axis],
                               original[frames, joints, up_axis], atol=atol, rtol=0)


@pytest.fixture(scope="module")
def loaded():
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics
    cache = {}

    def get(path):
        if path not in cache:
            motion = load_bvh(path)
            cache[path] = (motion, forward_kinematics(motion))
        return cache[path]
    return get


# ---------------------------------------------------------------- real clips

def _right_hand(names, feet):
    return next(names.index(n) for n in ("Hand_R", "RightHand", "RightWrist") if n in names)


def _stretched(clip, limb_end, peak):
    """Stretch the limb ending at ``limb_end(names, feet)`` about its root, then correct."""
    motion, original = clip
    skeleton = motion.skeleton
    feet = clip_feet(skeleton)
    root = limb_root(skeleton.parents, limb_end(list(skeleton.names), feet))
    pushed = stretch(original, skeleton.parents, root, bump(motion.n_frames, peak))
    result = apply_ground_constraint(pushed, original, feet, skeleton, motion.unit_scale,
                                     frame_time=motion.frame_time)
    return motion, original, result

@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clip_stretched_leg(path, loaded):
    # a right leg stretched up to 1.3 times about the hip, like an exaggeration of the leg
    motion, original, result = _stretched(loaded(path), lambda names, feet: feet[1][0], 1.3)
    skeleton = motion.skeleton
    metre = 1.0 / motion.unit_scale
    assert result.case == "lower_body"
    assert result.support.shape == (motion.n_frames, 2)
    assert result.support.any()
    assert result.penetrating_before > 0 and result.lowest_before < -10 * MM * metre
    assert result.frames_corrected >= result.penetrating_before
    assert result.frames_corrected == int(result.corrected.sum())
    # no point below the ground in any frame (1 mm), the ground taken from the original
    assert _checked_heights(result).min() >= -MM * metre
    assert result.lowest_after >= -MM * metre
    # feet in support keep their original height
    _assert_support_kept(result, original, atol=1e-6 * metre)
    # the helper root of Bandai Namco clips is not a body point
    if path.parent.name == "bandai":
        assert skeleton.names[result.helpers[0]] == "joint_Root"


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clip_stretched_arm(path, loaded):
    # the right arm three times longer, about the collar: the hand goes through the floor
    motion, original, result = _stretched(loaded(path), _right_hand, 3.0)
    skeleton = motion.skeleton
    feet = result.feet
    metre = 1.0 / motion.unit_scale
    assert result.case == "upper_body"
    assert not result.lift.any()
    assert _checked_heights(result).min() >= -MM * metre
    _assert_support_kept(result, original, atol=1e-9 * metre)
    # the legs are not touched where the original was above the ground
    legs = np.concatenate([np.arange(a, t + 1) for a, t in feet])
    alone = apply_ground_constraint(original, None, feet, skeleton, motion.unit_scale,
                                    frame_time=motion.frame_time)
    if alone.frames_corrected == 0:
        np.testing.assert_array_equal(result.positions[:, legs], original[:, legs])


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clip_support_and_ground_are_plausible(path, loaded):
    motion, original = loaded(path)
    feet = clip_feet(motion.skeleton)
    phases = support_phases(original, feet, motion.unit_scale, motion.frame_time)
    ground, how = estimate_ground(original, phases, motion.skeleton.parents)
    foot = np.concatenate([subtree(motion.skeleton.parents, ankle) for ankle, _ in feet])
    lowest = original[:, foot, 1].min() * motion.unit_scale
    ground_m = ground * motion.unit_scale
    # the floor is within a few centimetres of the lowest foot point (toe tips included)
    assert lowest - 1e-9 <= ground_m <= lowest + 0.1
    assert "support" in how
    # every clip has its feet on the floor a good part of the time
    assert phases.support.mean() > 0.05
    # support joints are slow: the median speed in support is well under a walking foot's
    speed = np.linalg.norm(np.gradient(original * motion.unit_scale, motion.frame_time, axis=0), axis=-1)
    frames, k = np.nonzero(phases.joint >= 0)
    assert np.median(speed[frames, phases.joint[frames, k]]) < 0.15


# ---------------------------------------------------------------- synthetic: the two cases

def test_upper_body_case_uses_the_papers_scale():
    original = standing(10)
    pushed = original.copy()
    # the right hand reaches 0.2 below the floor (y = 0) in frames 3..6; the elbow stays at 0.5
    pushed[3:7, 7] = (-0.2, 0.5, 0.1)
    pushed[3:7, 8] = (-0.2, -0.2, 0.3)
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT, ground=0.0)
    assert result.case == "upper_body"
    scale = 0.5 / (0.5 - (-0.2))           # h(J_above) / (h(J_above) - h(J_under))
    expected = pushed[3:7, 7] + scale * (pushed[3:7, 8] - pushed[3:7, 7])
    np.testing.assert_allclose(result.positions[3:7, 8], expected, atol=1e-12)
    np.testing.assert_allclose(result.positions[3:7, 8, 1], 0.0, atol=1e-12)
    np.testing.assert_array_equal(result.positions[:3], pushed[:3])
    np.testing.assert_array_equal(result.positions[3:7, :8], pushed[3:7, :8])
    assert result.frames_corrected == 4 and result.penetrating_before == 4
    assert result.lowest_before == pytest.approx(-0.2)
    assert result.lowest_after == pytest.approx(0.0, abs=1e-12)


def test_whole_chain_under_the_ground_is_shrunk_from_the_first_joint_above():
    original = standing(4)
    pushed = original.copy()
    pushed[:, 7] = (-0.2, -0.1, 0.2)       # elbow under
    pushed[:, 8] = (-0.2, -0.4, 0.4)       # hand further under
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT, ground=0.0)
    h = result.positions[..., 1]
    assert h.min() >= -1e-12
    assert h[:, 8].max() == pytest.approx(0.0, abs=1e-12)
    # J_above is the shoulder: the elbow and the hand move along the lines from it
    shoulder = pushed[0, 6]
    for j in (7, 8):
        before = pushed[0, j] - shoulder
        after = result.positions[0, j] - shoulder
        np.testing.assert_allclose(np.cross(before, after), 0.0, atol=1e-12)


def test_stretched_support_leg_lifts_the_character():
    original = standing(30)
    # the left foot is in the air, moving (no support); the right foot stands
    swing = np.linspace(0.0, 1.0, 30)
    original[:, 9:13, 2] += 0.3 * swing[:, None]
    original[:, 10:13, 1] += 0.2
    pushed = stretch(original, PARENTS, 13, 1.2)    # right leg 20 % longer: the right foot goes under
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT)
    assert result.case == "lower_body"
    assert result.support[:, 1].all() and not result.support[:, 0].any()
    depth = original[:, 16, 1] - pushed[:, 16, 1]   # how far the right toe sank
    np.testing.assert_allclose(result.lift, depth, atol=1e-12)
    # lifted as a whole: the shape of the exaggerated pose is kept
    np.testing.assert_allclose(result.positions - result.positions[:, :1], pushed - pushed[:, :1], atol=1e-12)
    _assert_support_kept(result, original, atol=1e-12)
    assert _checked_heights(result).min() >= -1e-12


def test_other_support_foot_gets_its_leg_shrunk():
    original = standing(30)
    pushed = stretch(original, PARENTS, 13, 1.2)    # both feet in support, the right leg stretched
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT)
    assert result.support.all()
    np.testing.assert_array_equal(result.lift, 0.0)   # the left foot did not move: no lift
    np.testing.assert_array_equal(result.positions[:, :13], pushed[:, :13])
    _assert_support_kept(result, original, atol=1e-12)
    assert _checked_heights(result).min() >= -1e-12
    # J_above is the knee (the stretched ankle is under the toe's level too): the leg below it shrinks
    np.testing.assert_array_equal(result.positions[:, 13:15], pushed[:, 13:15])
    knee = pushed[:, 14]
    for j in (15, 16):
        np.testing.assert_allclose(np.cross(pushed[:, j] - knee, result.positions[:, j] - knee), 0.0, atol=1e-12)


def test_new_lowest_joint_is_not_the_support_joint():
    original = standing(20)
    original[:, 9:13, 1] += 0.25                    # the left leg is lifted and still: not support
    original[:, 9:13, 2] += np.linspace(0, 0.5, 20)[:, None]
    pushed = original.copy()
    pushed[:, 11:13] = stretch(original, PARENTS, 9, 1.8)[:, 11:13]   # the left foot goes far below
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT)
    assert result.case == "lower_body"
    assert result.support[:, 1].all() and not result.support[:, 0].any()
    _assert_support_kept(result, original, atol=1e-12)
    assert _checked_heights(result).min() >= -1e-12
    assert result.frames_corrected == 20


def test_nothing_to_do_changes_nothing():
    original = standing(20)
    original[:, 3:9, 2] += np.sin(np.linspace(0, 3, 20))[:, None] * 0.1
    result = apply_ground_constraint(original, None, FEET, PARENTS, 1.0, frame_time=DT)
    np.testing.assert_array_equal(result.positions, original)
    assert result.frames_corrected == 0 and result.penetrating_before == 0
    assert result.case == "upper_body"
    assert result.ground == pytest.approx(0.03)     # the toes rest at 3 cm


def test_units_are_metres_whatever_the_file_units():
    original = standing(40)
    original[:, 13:17, 1] += 0.1 * np.sin(np.linspace(0, 2 * np.pi, 40))[:, None] ** 2
    pushed = stretch(original, PARENTS, 9, 1.3)
    in_m = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT)
    in_cm = apply_ground_constraint(pushed * 100, original * 100, FEET, PARENTS, 0.01, frame_time=DT)
    np.testing.assert_array_equal(in_m.support, in_cm.support)
    np.testing.assert_allclose(in_cm.positions, in_m.positions * 100, atol=1e-9)
    assert in_cm.summary()["ground_m"] == pytest.approx(in_m.summary()["ground_m"])


def test_other_up_axis():
    original = standing(20)
    pushed = stretch(original, PARENTS, 13, 1.2)
    z_up = np.stack([pushed[..., 0], -pushed[..., 2], pushed[..., 1]], axis=-1)
    z_orig = np.stack([original[..., 0], -original[..., 2], original[..., 1]], axis=-1)
    y = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT)
    z = apply_ground_constraint(z_up, z_orig, FEET, PARENTS, 1.0, 2, frame_time=DT)
    np.testing.assert_allclose(z.positions[..., 2], y.positions[..., 1], atol=1e-12)


# ---------------------------------------------------------------- support phases

def _one_foot(height, speed_noise=0.0, seed=0):
    """Positions (F, 17, 3) whose left toe and ankle follow ``height`` (metres above rest)."""
    n = len(height)
    positions = standing(n)
    positions[:, 11:13, 1] += np.asarray(height)[:, None]
    if speed_noise:
        rng = np.random.default_rng(seed)
        positions[:, 11:13] += rng.normal(0, speed_noise, (n, 1, 3))
    return positions


def test_hysteresis_stops_flicker():
    n = 120
    t = np.arange(n)
    # hovering around the 4 cm threshold, +-1 cm
    height = 0.04 + 0.01 * np.where(t % 2 == 0, 1.0, -1.0)
    height[:20] = 0.0
    positions = _one_foot(height)
    plain = support_phases(positions, FEET, 1.0, 1 / 120, hysteresis=1.0, min_duration=0.0,
                           speed_threshold=10.0)
    kept = support_phases(positions, FEET, 1.0, 1 / 120, hysteresis=1.5, min_duration=0.0,
                          speed_threshold=10.0)
    flips = lambda s: int(np.count_nonzero(np.diff(s[:, 0].astype(int))))  # noqa: E731
    assert flips(plain.support) > 40
    assert flips(kept.support) == 0 and kept.support[:, 0].all()


def test_minimum_duration_and_gaps():
    n = 120
    height = np.full(n, 0.3)
    height[10:50] = 0.0        # a long support phase
    height[30:33] = 0.3        # a 3-frame glitch inside it (a gap to fill)
    height[80:83] = 0.0        # a 3-frame touch in the air (too short)
    positions = _one_foot(height)
    phases = support_phases(positions, FEET, 1.0, 1 / 120, speed_threshold=1e9, min_duration=0.05)
    s = phases.support[:, 0]
    assert s[10:50].all()
    assert not s[80:83].any() and not s[:10].any() and not s[50:].any()
    # at the clip's ends a short phase may be a cut one: kept
    edge = support_phases(positions[80:], FEET, 1.0, 1 / 120, speed_threshold=1e9, min_duration=0.05)
    assert edge.support[:3, 0].all() and not edge.support[3:, 0].any()
    again = support_phases(positions, FEET, 1.0, 1 / 120, speed_threshold=1e9, min_duration=0.0)
    assert not again.support[30:33, 0].any() and again.support[80:83, 0].all()


def test_speed_threshold_in_metres_per_second():
    n = 90
    positions = standing(n)
    # the left foot slides on the floor at 0.5 m/s: low but fast, not support
    positions[:, 11:13, 2] += 0.5 * np.arange(n)[:, None] * DT
    phases = support_phases(positions, FEET, 1.0, DT)
    assert not phases.support[:, 0].any() and phases.support[:, 1].all()
    slow = support_phases(positions, FEET, 1.0, DT, speed_threshold=0.6)
    assert slow.support[:, 0].all()


def test_support_joint_is_the_lower_point():
    positions = standing(30)
    phases = support_phases(positions, FEET, 1.0, DT)
    assert (phases.joint[:, 0] == 12).all() and (phases.joint[:, 1] == 16).all()
    positions[:, 12, 1] = 0.2                        # the toe raised: the ankle is lower
    phases = support_phases(positions, FEET, 1.0, DT)
    assert (phases.joint[:, 0] == 11).all()


def test_ground_without_support_and_given_ground():
    positions = standing(30)
    positions[:, 9:17, 1] += 0.5                       # jumping, feet up and moving
    positions[:, :, 2] += np.arange(30)[:, None] * 0.05
    result = apply_ground_constraint(positions, None, FEET, PARENTS, 1.0, frame_time=DT)
    assert not result.support.any()
    assert "no support" in result.ground_how
    assert result.ground == pytest.approx(0.53)
    given = apply_ground_constraint(positions, None, FEET, PARENTS, 1.0, frame_time=DT, ground=0.6)
    assert given.ground_how == "given" and given.positions[..., 1].min() >= 0.6 - 1e-12


def test_static_helper_root_is_left_out():
    base = standing(20)
    helper = np.zeros((20, 1, 3))                     # a root on the floor at the origin
    positions = np.concatenate([helper, base], axis=1)
    parents = np.concatenate([[-1], PARENTS + 1])
    parents[1] = 0
    feet = tuple((a + 1, t + 1) for a, t in FEET)
    assert helper_points(parents, positions) == (0,)
    result = apply_ground_constraint(positions, None, feet, parents, 1.0, frame_time=DT)
    assert result.helpers == (0,) and result.frames_corrected == 0


def test_body_map_feet():
    from workbench.motion.bodymap import BodyMap, Segment
    segments = {"left_foot": Segment("left_foot", 11, 12), "right_foot": Segment("right_foot", 15, 16)}
    body = BodyMap(segments=segments, groups={}, how="test")
    assert foot_points(body) == FEET
    a = apply_ground_constraint(stretch(standing(10), PARENTS, 13, 1.2), standing(10), body, PARENTS,
                                1.0, frame_time=DT)
    b = apply_ground_constraint(stretch(standing(10), PARENTS, 13, 1.2), standing(10), FEET, PARENTS,
                                1.0, frame_time=DT)
    np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize("kwargs, message", [
    (dict(original=np.zeros((5, 17, 3))), "expected"),
    (dict(feet=((11,),)), "pair"),
    (dict(feet=((11, 99),)), "out of range"),
    (dict(parents=np.zeros(3, dtype=int)), "parents"),
    (dict(up_axis=3), "up_axis"),
])
def test_errors_name_the_field(kwargs, message):
    args = dict(original=None, feet=FEET, parents=PARENTS, unit_scale=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        apply_ground_constraint(standing(10), frame_time=DT, **args)


def test_empty_clip_is_refused():
    with pytest.raises(ValueError, match="F >= 1 and P >= 1"):
        apply_ground_constraint(np.zeros((0, 17, 3)), None, FEET, PARENTS, 1.0, frame_time=DT)


def test_single_frame():
    result = apply_ground_constraint(stretch(standing(1), PARENTS, 13, 1.3), standing(1), FEET, PARENTS, 1.0,
                                     frame_time=DT)
    assert result.support.all() and _checked_heights(result).min() >= -1e-12
    _assert_support_kept(result, standing(1), atol=1e-12)


def test_non_finite_positions_are_refused():
    positions = standing(10)
    positions[4, 2, 1] = np.nan
    with pytest.raises(ValueError, match="frame 4"):
        apply_ground_constraint(positions, None, FEET, PARENTS, 1.0, frame_time=DT)


def test_arm_groups_are_independent():
    # both arms under the ground: each is shrunk from its own shoulder
    original = standing(5)
    pushed = original.copy()
    for arm, side in ((L_ARM, 1), (R_ARM, -1)):
        pushed[:, arm[2]] = (0.2 * side, -0.3, 0.4)
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT, ground=0.0)
    np.testing.assert_allclose(result.positions[:, [5, 8], 1], 0.0, atol=1e-12)
    np.testing.assert_array_equal(result.positions[:, [4, 7]], pushed[:, [4, 7]])


@pytest.fixture(scope="module")
def exaggeration():
    from workbench.exaggeration.velocity import ExaggerationOrder, exaggerate
    from workbench.motion.bodymap import body_map

    return ExaggerationOrder, exaggerate, body_map


@pytest.mark.shared_data
@pytest.mark.parametrize("group", ["right_leg", "both_legs", "left_arm"])
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clip_after_the_papers_exaggeration(path, group, loaded, exaggeration):
    ExaggerationOrder, exaggerate, body_map = exaggeration
    motion, original = loaded(path)
    body = body_map(motion.skeleton)
    order = ExaggerationOrder(group, 3.0, 0.2 * motion.duration, 0.5 * motion.duration)
    exaggerated = exaggerate(original, motion.frame_time, body, order)
    result = apply_ground_constraint(exaggerated.positions, exaggerated.original, body, motion.skeleton,
                                     motion.unit_scale, frame_time=motion.frame_time)
    metre = 1.0 / motion.unit_scale
    assert result.feet == foot_points(body)
    assert result.case == ("upper_body" if group == "left_arm" else "lower_body")
    assert _checked_heights(result).min() >= -MM * metre
    # an extreme exaggeration can put a support foot above the hips: those frames are reported
    _assert_support_kept(result, original, atol=1e-6 * metre, missed_at_most=0.05)
    assert result.frames_corrected >= result.penetrating_before


@given(root=st.sampled_from([3, 6, 9, 13]), peak=st.one_of(st.floats(0.6, 0.95), st.floats(1.05, 2.5)),
       start=st.integers(0, 30), length=st.integers(3, 40), lifted=st.booleans())
def test_property_both_aims_hold_on_the_figure(root, peak, start, length, lifted):
    n = 48
    original = standing(n)
    if lifted:  # the left foot steps: up and forward in the middle of the clip, planted at both ends
        step = np.sin(np.linspace(0.0, np.pi, n)) ** 2
        original[:, 10:13, 1] += 0.15 * step[:, None]
        original[:, 10:13, 2] += 0.3 * np.linspace(0.0, 1.0, n)[:, None]
    factor = np.ones(n)
    stop = min(n, start + length)
    factor[start:stop] = 1.0 + (peak - 1.0) * np.sin(np.linspace(0.0, np.pi, stop - start)) ** 2
    pushed = stretch(original, PARENTS, root, factor)
    result = apply_ground_constraint(pushed, original, FEET, PARENTS, 1.0, frame_time=DT)
    assert result.case == ("lower_body" if root in (9, 13) else "upper_body")
    assert _checked_heights(result).min() >= -1e-9
    _assert_support_kept(result, original, atol=1e-9)
    assert np.isfinite(result.positions).all()
    untouched = ~result.corrected
    np.testing.assert_array_equal(result.positions[untouched], pushed[untouched])
