"""The velocity-curve exaggeration (method-math §2): analytic cases and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.exaggeration.velocity import (
    ExaggerationOrder, _smooth_shape, exaggerate, segment_stretch, window_frames,
)
from workbench.motion.bodymap import BodyMap, LimbGroup, body_map
from workbench.motion.kinematics import forward_kinematics_values
from workbench.motion.sample_clips import standard_skeleton
from workbench.motion.skeleton import Motion

from tests.motion.randomrigs import frame_times, random_skeleton, seeds, smooth_values, subtree

SKELETON = standard_skeleton()
BODY = body_map(SKELETON)
GROUPS = tuple(BODY.groups)
FRAME_TIME = 1 / 30


def moving_positions(seed: int, n_frames: int = 60, amplitude: float = 30.0):
    """FK of smooth random channel curves on the standard skeleton, (F, P, 3)."""
    rng = np.random.default_rng(seed)
    n_channels = sum(len(c) for c in SKELETON.channels)
    t = np.arange(n_frames)[:, None] * FRAME_TIME
    freq = rng.uniform(0.2, 1.5, n_channels)
    phase = rng.uniform(0, 2 * np.pi, n_channels)
    values = amplitude * rng.uniform(0.2, 1.0, n_channels) * np.sin(2 * np.pi * freq * t + phase)
    values[:, :3] = rng.normal(0, 5, 3) * t + np.array([0.0, 95.0, 0.0])
    return forward_kinematics_values(SKELETON, values)


def point_of_line(n_frames=1001, T=1.0, velocity=(2.0, 0.0, 0.0)):
    """Two points: a root at rest and a child moving at constant velocity."""
    t = np.linspace(0, T, n_frames)
    positions = np.zeros((n_frames, 2, 3))
    positions[:, 1] = np.asarray(velocity)[None] * t[:, None] + np.array([0.0, 1.0, 0.0])
    group = LimbGroup("left_arm", 0, 1, (0, 1), (), ((0, 1),))
    return positions, t[1] - t[0], BodyMap(segments={}, groups={"left_arm": group}, how="test")


def test_constant_velocity_matches_the_derivation():
    positions, dt, bmap = point_of_line()
    result = exaggerate(positions, dt, bmap, ExaggerationOrder("left_arm", 3.0, 0.0, 1.0))
    d = result.details
    # I1 = c T^2 / 2, I2 = c T^3 / 3 for s = c t, c = 2: b = 12 / T, a = -18 / T^2.
    assert d["b"][0] == pytest.approx(12.0, rel=1e-9)
    assert d["a"][0] == pytest.approx(-18.0, rel=1e-9)
    # The joint overshoots to ~1.594 x its displacement, then comes back (follow-through).
    x = result.positions[:, 1, 0] / 2.0
    assert 1.59 < x.max() < 1.595
    assert x[-1] == pytest.approx(1.0, abs=1e-12)
    # F(T) = 1 + 12 - 18 = -5: the velocity jumps at the end of the window.
    assert result.factor[-1, 1, 0] == pytest.approx(-5.0, rel=1e-9)
    # y and z do not move: reported as fall-backs, not changed.
    assert {(f["axis"], f["reason"]) for f in result.fallbacks} == {("y", "still"), ("z", "still")}
    assert result.method == "paper"


def test_smooth_variant_has_no_velocity_jump():
    positions, dt, bmap = point_of_line()
    result = exaggerate(positions, dt, bmap, ExaggerationOrder("left_arm", 3.0, 0.0, 1.0, smooth=True))
    F = result.factor[:, 1, 0]
    assert F[0] == pytest.approx(1.0) and F[-1] == pytest.approx(1.0, abs=1e-12)
    assert F.max() == pytest.approx(3.0, abs=1e-5)
    assert result.positions[-1, 1, 0] == pytest.approx(2.0, abs=1e-12)
    assert result.method == "smooth"


def test_back_and_forth_falls_back_and_says_so():
    t = np.linspace(0, 1, 61)
    positions = np.zeros((61, 2, 3))
    positions[:, 1, 0] = np.sin(2 * np.pi * t)  # out and back: I1 ~ 0 relative to the motion
    positions[:, 1, 1] = 1.0 + t ** 2
    group = LimbGroup("left_arm", 0, 1, (0, 1), (), ((0, 1),))
    bmap = BodyMap(segments={}, groups={"left_arm": group})
    result = exaggerate(positions, t[1], bmap, ExaggerationOrder("left_arm", 2.0, 0.0, 1.0))
    reasons = {f["axis"]: f["reason"] for f in result.fallbacks}
    assert reasons["x"] in ("peak outside", "no peak")
    assert "y" not in reasons
    np.testing.assert_array_equal(result.positions[:, 1, 0], positions[:, 1, 0])


def test_errors_are_clear():
    positions = moving_positions(0)
    with pytest.raises(ValueError, match="unknown limb group 'tail'"):
        exaggerate(positions, FRAME_TIME, BODY, ExaggerationOrder("tail", 2.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="holds 0 frame"):
        exaggerate(positions, FRAME_TIME, BODY, ExaggerationOrder("left_arm", 2.0, 10.0, 1.0))
    with pytest.raises(ValueError, match="positive duration"):
        exaggerate(positions, FRAME_TIME, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, -1.0))
    with pytest.raises(ValueError, match="magnitude must be a positive"):
        exaggerate(positions, FRAME_TIME, BODY, ExaggerationOrder("left_arm", 0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match=r"shape \(F, P, 3\)"):
        exaggerate(positions[..., :2], FRAME_TIME, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, 1.0))
    assert window_frames(100, 0.1, 9.5, 5.0) == (95, 100)


orders = st.builds(
    ExaggerationOrder,
    group=st.sampled_from(GROUPS),
    magnitude=st.floats(0.3, 5.0),
    start=st.floats(0.0, 1.2),
    duration=st.floats(0.2, 1.5),
    smooth=st.booleans(),
)


@given(order=orders, seed=st.integers(0, 10_000))
def test_properties(order, seed):
    positions = moving_positions(seed)
    size = np.ptp(positions[0], axis=0).max()
    result = exaggerate(positions, FRAME_TIME, BODY, order)
    first, stop = result.window
    original = positions
    assert np.array_equal(result.original, original)
    # Nothing outside the window moves; nothing outside the group moves.
    np.testing.assert_array_equal(result.positions[:first], original[:first])
    np.testing.assert_array_equal(result.positions[stop:], original[stop:])
    others = np.setdiff1d(np.arange(SKELETON.n_points), BODY.groups[order.group].points)
    np.testing.assert_array_equal(result.positions[:, others], original[:, others])
    # Continuity at both edges, and the displacement over the window is kept.
    np.testing.assert_allclose(result.positions[first], original[first], atol=1e-9 * size)
    np.testing.assert_allclose(result.positions[stop - 1], original[stop - 1], atol=1e-6)
    # max F = B wherever solved.
    d = result.details
    T = d["T"]
    solved = d["solved"].ravel()
    if order.smooth:
        u = np.linspace(0, 1, 20001)[:, None]
        F = 1 + d["lam"] * _smooth_shape(u, d["J1"], d["J2"])
    else:
        tt = np.linspace(0, T, 20001)[:, None]
        F = 1 + d["b"] * tt + d["a"] * tt ** 2
    if order.magnitude != 1.0 and solved.any():
        # B > 1 is the peak of F; B < 1 (a damping) its trough.
        extreme = F[:, solved].max(axis=0) if order.magnitude > 1 else F[:, solved].min(axis=0)
        np.testing.assert_allclose(extreme, order.magnitude, rtol=1e-6)
        if order.smooth:  # the larger lobe carries B: 2 - B <= F <= B (B <= F <= 2 - B)
            other = F[:, solved].min(axis=0) if order.magnitude > 1 else F[:, solved].max(axis=0)
            assert np.all(np.abs(other - 1) <= abs(order.magnitude - 1) * (1 + 1e-6))
    np.testing.assert_allclose(F[:, ~solved], 1.0)
    if order.magnitude != 1.0:
        assert len(result.fallbacks) == int((~solved).sum())
    assert 0.0 <= result.fade.min() and result.fade.max() <= 1.0
    assert np.all(result.fade[:first] == 0) and np.all(result.fade[stop:] == 0)
    # The velocities for plotting: exaggerated = F x original.
    np.testing.assert_allclose(result.velocities_exaggerated,
                               result.factor * result.velocities_original, atol=1e-9)


@given(seed=seeds, n_joints=st.integers(2, 14), n_frames=st.integers(8, 150),
       frame_time=frame_times, magnitude=st.floats(0.3, 5.0), start=st.floats(0.0, 0.8),
       duration=st.floats(0.05, 3.0), smooth=st.booleans())
def test_properties_on_random_rigs(seed, n_joints, n_frames, frame_time, magnitude, start,
                                   duration, smooth):
    # Any topology, bone lengths, channel orders, clip length and frame rate; the
    # group is the subtree below a random joint.
    rng = np.random.default_rng(seed)
    skeleton = random_skeleton(rng, n_joints)
    positions = forward_kinematics_values(skeleton, smooth_values(rng, skeleton, n_frames,
                                                                  frame_time))
    roots = [j for j in range(skeleton.n_points) if len(subtree(skeleton, j)) > 1]
    root = roots[int(rng.integers(len(roots)))]
    points = subtree(skeleton, root)
    bmap = BodyMap(segments={}, groups={"left_arm": LimbGroup("left_arm", root, points[1], points,
                                                              (), ())})
    clip = n_frames * frame_time
    order = ExaggerationOrder("left_arm", magnitude, start * clip, duration * clip, smooth)
    try:
        first, stop = window_frames(n_frames, frame_time, order.start, order.duration)
    except ValueError:
        with pytest.raises(ValueError, match="needs at least 3"):
            exaggerate(positions, frame_time, bmap, order)
        return
    result = exaggerate(positions, frame_time, bmap, order)
    assert result.window == (first, stop)
    np.testing.assert_array_equal(result.positions[:first], positions[:first])
    np.testing.assert_array_equal(result.positions[stop:], positions[stop:])
    others = np.setdiff1d(np.arange(skeleton.n_points), points)
    np.testing.assert_array_equal(result.positions[:, others], positions[:, others])
    np.testing.assert_array_equal(result.positions[:, root], positions[:, root])
    size = max(1.0, np.ptp(positions, axis=(0, 1)).max())
    np.testing.assert_allclose(result.positions[first], positions[first], atol=1e-9 * size)
    assert np.isfinite(result.positions).all()
    assert 0.0 <= result.fade.min() and result.fade.max() <= 1.0
    np.testing.assert_allclose(result.velocities_exaggerated,
                               result.factor * result.velocities_original, atol=1e-9 * size)
    if magnitude == 1.0:
        np.testing.assert_allclose(result.positions, positions, atol=1e-9 * size)


@given(group=st.sampled_from(GROUPS), seed=st.integers(0, 10_000), smooth=st.booleans(),
       start=st.floats(0.0, 1.0), duration=st.floats(0.2, 1.0))
def test_magnitude_one_changes_nothing(group, seed, smooth, start, duration):
    positions = moving_positions(seed)
    result = exaggerate(positions, FRAME_TIME, BODY, ExaggerationOrder(group, 1.0, start, duration, smooth))
    np.testing.assert_allclose(result.positions, positions, atol=1e-9, rtol=0)
    assert np.all(result.factor == 1.0) and np.all(result.fade == 0.0)


def test_arm_stretches_and_the_rest_of_the_body_stays():
    positions = moving_positions(3, amplitude=40.0)
    result = exaggerate(positions, FRAME_TIME, BODY, ExaggerationOrder("right_arm", 3.0, 0.2, 1.2))
    stretch = segment_stretch(result, BODY)
    assert set(stretch) == {"right_upper_arm", "right_forearm", "right_hand"}
    assert max(stretch.values()) > 1.2
    assert result.frames_changed > 0


def test_a_window_at_the_first_frame_does_not_throw_the_hand_away():
    # On the punch clip a window starting at frame 0 gives one coordinate a
    # quadratic peaking just after T / 20; its far end reverses small velocities
    # hundreds of times. That coordinate falls back ("overshoot") instead.
    from tests.conftest import SAMPLE_DATA
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics

    motion = load_bvh(SAMPLE_DATA / "clips" / "punch.bvh")
    positions = forward_kinematics(motion) * motion.unit_scale
    body = body_map(motion.skeleton)
    result = exaggerate(positions, motion.frame_time, body, ExaggerationOrder("right_arm", 2.0, 0.0, 1.0))
    departure = np.linalg.norm(result.positions - result.original, axis=-1).max()
    assert departure < 0.5  # metres; the arm is about 0.6 m long
    assert "overshoot" in {f["reason"] for f in result.fallbacks}


def test_an_out_and_back_punch_keeps_its_limbs_near_their_length():
    # Right arm, B 2.5 over the punch's strike and return: without the
    # overshoot fall-back the upper arm came out 33 times its length.
    from tests.conftest import SAMPLE_DATA
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics

    motion = load_bvh(SAMPLE_DATA / "clips" / "punch.bvh")
    positions = forward_kinematics(motion) * motion.unit_scale
    body = body_map(motion.skeleton)
    result = exaggerate(positions, motion.frame_time, body, ExaggerationOrder("right_arm", 2.5, 1.0, 0.7))
    stretch = segment_stretch(result, body)
    assert stretch["right_upper_arm"] < 2.0 and stretch["right_forearm"] < 2.0
