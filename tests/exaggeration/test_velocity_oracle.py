"""The velocity-curve exaggeration against values worked out independently.

The trajectories here are polynomials in t, so every integral of the method
(I1, I2, J1, J2, s_e) is computed exactly with numpy's polynomial algebra, not
with the spline and Gauss quadrature the implementation uses. Around them: the
window's frame arithmetic and its messages, the fall-back thresholds at their
boundaries, and the invariances a user relies on (file unit, place of the
character, frame rate).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from numpy.polynomial import polynomial as poly

from workbench.exaggeration.velocity import (
    MAGNITUDE_LIMIT, ExaggerationOrder, ExaggerationResult, _smooth_extremes, _solve_paper,
    exaggerate, segment_stretch, window_frames,
)
from workbench.motion.bodymap import BodyMap, LimbGroup, Segment

GROUP = LimbGroup("left_arm", 0, 1, (0, 1), ("left_forearm",), ((0, 1),))
BODY = BodyMap(segments={"left_forearm": Segment("left_forearm", 0, 1)},
               groups={"left_arm": GROUP}, how="test")


def rig(curves, T, n_frames=401, offset=(0.0, 0.0, 0.0)):
    """A root at rest and a child whose x, y, z follow polynomials in t (coefficients,
    lowest first; None for a still coordinate) over [0, T]."""
    t = np.linspace(0.0, T, n_frames)
    positions = np.zeros((n_frames, 2, 3)) + np.asarray(offset)
    positions[:, 1, 1] += 1.0
    for axis, c in enumerate(curves):
        if c is not None:
            positions[:, 1, axis] += poly.polyval(t, c)
    return positions, t[1] - t[0], t


def integral(c, T):
    return poly.polyval(T, poly.polyint(c))


def paper_by_hand(s, T, B):
    """a, b, I1, I2 and the exaggerated trajectory's coefficients for s(t) = poly s."""
    v = poly.polyder(s)
    I1, I2 = integral(poly.polymul([0, 1], v), T), integral(poly.polymul([0, 0, 1], v), T)
    b, a = 4 * (B - 1) * I1 / I2, -4 * (B - 1) * I1 ** 2 / I2 ** 2
    return a, b, I1, I2, poly.polyint(poly.polymul([1, b, a], v))


def smooth_by_hand(s, T, B):
    """lam, J1, J2, F's coefficients in t and s_e's, with the lobes found on a dense grid."""
    v = poly.polyder(s)
    u = np.array([0, 1 / T])            # u = t / T
    one_minus_u = np.array([1, -1 / T])
    J1 = integral(poly.polymul(poly.polymul(u, one_minus_u), v), T)
    J2 = integral(poly.polymul(poly.polymul(poly.polymul(u, u), one_minus_u), v), T)
    h = poly.polymul(poly.polymul(u, one_minus_u), [J2, -J1 / T])
    grid = poly.polyval(np.linspace(0, T, 200001), h)
    lobe = grid.max() if grid.max() >= -grid.min() else grid.min()
    lam = (B - 1) / lobe
    F = poly.polyadd([1.0], lam * h)
    return lam, J1, J2, F, poly.polyint(poly.polymul(F, v))


@pytest.mark.parametrize("B", [1.5, 2.0, 3.0, 0.5])
def test_paper_quadratic_on_an_accelerating_joint_by_hand(B):
    # x = 3 (t/2)^2 on T = 2 s: v = 1.5 t, I1 = 4, I2 = 6, t* = 0.75 s; nothing falls back.
    T = 2.0
    s = [0.0, 0.0, 0.75]
    positions, dt, t = rig([s, None, None], T)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", B, 0.0, T))
    a, b, I1, I2, s_e = paper_by_hand(s, T, B)
    assert (I1, I2) == pytest.approx((4.0, 6.0))
    d = result.details
    assert d["I1"][0] == pytest.approx(I1, rel=1e-9) and d["I2"][0] == pytest.approx(I2, rel=1e-9)
    assert d["a"][0] == pytest.approx(a, rel=1e-9) and d["b"][0] == pytest.approx(b, rel=1e-9)
    np.testing.assert_allclose(result.factor[:, 1, 0], poly.polyval(t, [1, b, a]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.positions[:, 1, 0], poly.polyval(t, s_e), rtol=0, atol=1e-9)
    assert [f for f in result.fallbacks if f["axis"] == "x"] == []
    np.testing.assert_array_equal(result.positions[:, :, 1:], positions[:, :, 1:])


@pytest.mark.parametrize("B", [2.0, 3.0, 0.5])
def test_smooth_cubic_on_an_accelerating_joint_by_hand(B):
    T = 2.0
    s = [0.0, 0.0, 0.75]
    positions, dt, t = rig([s, None, None], T)
    order = ExaggerationOrder("left_arm", B, 0.0, T, smooth=True)
    result = exaggerate(positions, dt, BODY, order)
    lam, J1, J2, F, s_e = smooth_by_hand(s, T, B)
    d = result.details
    assert d["J1"][0] == pytest.approx(J1, rel=1e-9) and d["J2"][0] == pytest.approx(J2, rel=1e-9)
    assert d["lam"][0] == pytest.approx(lam, rel=1e-6)
    np.testing.assert_allclose(result.factor[:, 1, 0], poly.polyval(t, F), rtol=0, atol=1e-6)
    np.testing.assert_allclose(result.positions[:, 1, 0], poly.polyval(t, s_e), rtol=0, atol=1e-6)
    assert {(f["axis"], f["reason"]) for f in result.fallbacks} == {("y", "still"), ("z", "still")}
    # The larger lobe carries B: the other keeps F within 2 - B of 1.
    F_dense = poly.polyval(np.linspace(0, T, 20001), F)
    extreme, other = (F_dense.max(), F_dense.min()) if B > 1 else (F_dense.min(), F_dense.max())
    assert extreme == pytest.approx(B, abs=1e-6)
    assert abs(other - 1) < abs(B - 1)


def overshoot_case(alpha, B=2.0, T=1.0, big=None):
    """x = u - alpha u^2 (u = t / T): the closer alpha is to 2/3, the earlier the
    quadratic's peak and the farther its far end takes the joint."""
    s = [0.0, 1.0 / T, -alpha / T ** 2]
    positions, dt, t = rig([s, None, big], T)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", B, 0.0, T))
    a, b, I1, I2, s_e = paper_by_hand(s, T, B)
    departure = np.abs(poly.polyval(t, s_e) - poly.polyval(t, s)).max() / np.ptp(poly.polyval(t, s))
    return result, departure, poly.polyval(t, s_e)


def test_a_departure_of_1_5_extents_at_B_2_is_kept():
    # The limit at B = 2 is 2 x max(|B - 1|, 0.5) = 2 extents.
    result, departure, s_e = overshoot_case(0.614)
    assert 1.4 < departure < 1.6
    assert [f for f in result.fallbacks if f["axis"] == "x"] == []
    np.testing.assert_allclose(result.positions[:, 1, 0], s_e, rtol=0, atol=1e-9)


@pytest.mark.parametrize("big", [None, [0.0, 1000.0]])
def test_a_departure_of_2_5_extents_at_B_2_falls_back_per_coordinate(big):
    # alpha = 5/8: the peak is at T / 8, the joint leaves its path by 2.56 extents.
    # A large move on another coordinate (z, 1000 units) does not hide it: the
    # limit is measured on each coordinate's own extent.
    result, departure, _ = overshoot_case(0.625, big=big)
    assert 2.5 < departure < 2.6
    assert {"point": 1, "axis": "x", "reason": "overshoot"} in result.fallbacks
    positions = result.original
    np.testing.assert_array_equal(result.positions[:, 1, 0], positions[:, 1, 0])
    assert np.all(result.factor[:, 1, 0] == 1.0)
    assert result.details["a"][0] == 0.0 and result.details["b"][0] == 0.0
    if big is not None:
        assert not result.details["solved"][0, 0] and result.details["solved"][0, 2]


def test_a_peak_before_a_twentieth_of_the_window_falls_back():
    # alpha = 0.655 puts the peak at 0.046 T.
    s = [0.0, 1.0, -0.655]
    positions, dt, _ = rig([s, None, None], 1.0)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, 1.0))
    assert {"point": 1, "axis": "x", "reason": "peak outside"} in result.fallbacks
    np.testing.assert_array_equal(result.positions, positions)


# A cubic whose J1 and J2 are both zero: u - 5/2 u^2 + 5/3 u^3 (worked out by hand
# from J1 = -int (1 - 2u) f du, J2 = -int (2u - 3u^2) f du).
NO_SMOOTH_PEAK = np.array([0.0, 1.0, -2.5, 5 / 3])


def test_smooth_without_a_peak_falls_back_and_keeps_F_at_exactly_1():
    T = 1.0
    positions, dt, _ = rig([1e4 * NO_SMOOTH_PEAK, None, None], T)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, T, smooth=True))
    assert {(f["axis"], f["reason"]) for f in result.fallbacks} == {
        ("x", "no peak"), ("y", "still"), ("z", "still")}
    np.testing.assert_array_equal(result.positions, positions)
    assert np.all(result.factor == 1.0)
    assert np.all(result.details["lam"] == 0.0)
    # The paper's quadratic does have a peak for it (I1 = T / 12, I2 = T^2 / 30).
    paper = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, T))
    assert [f for f in paper.fallbacks if f["axis"] == "x"] == []


@pytest.mark.parametrize("T", [0.5, 30.0])
def test_no_peak_thresholds_follow_the_window_length(T):
    # x: sin(2 pi u) + 1e-10 u, out and back (I1 = 5e-11 T, against the threshold
    # 1e-9 T x its travel of 4); y: u - (2/3 - 2e-11) u^2, whose I2 is 1e-11 T^2
    # (threshold 1e-9 T^2 x its travel of 0.42). Both have no peak at any T.
    n = int(round(T * 30)) + 1
    t = np.linspace(0.0, T, n)
    u = t / T
    positions = np.zeros((n, 2, 3))
    positions[:, 1, 0] = np.sin(2 * np.pi * u) + 1e-10 * u
    positions[:, 1, 1] = 1.0 + u - (2 / 3 - 2e-11) * u ** 2
    result = exaggerate(positions, t[1], BODY, ExaggerationOrder("left_arm", 2.0, 0.0, T))
    reasons = {f["axis"]: f["reason"] for f in result.fallbacks}
    assert reasons == {"x": "no peak", "y": "no peak", "z": "still"}
    np.testing.assert_array_equal(result.positions, positions)


@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("unit", [1e-12, 1e6])
def test_the_result_does_not_depend_on_the_file_unit(unit, smooth):
    s = [0.0, 0.3, 0.75, -0.2]
    positions, dt, _ = rig([s, [0.0, 0.0, 0.4], None], 2.0)
    order = ExaggerationOrder("left_arm", 2.5, 0.0, 2.0, smooth=smooth)
    reference = exaggerate(positions, dt, BODY, order)
    scaled = exaggerate(positions * unit, dt, BODY, order)
    np.testing.assert_allclose(scaled.positions / unit, reference.positions, rtol=1e-9, atol=1e-9)
    assert scaled.fallbacks == reference.fallbacks == [{"point": 1, "axis": "z", "reason": "still"}]


def test_a_small_move_far_from_the_origin_is_exaggerated_like_at_the_origin():
    # Stillness is judged against the body's size (1 unit), not its distance from
    # the origin (1e6 units): a 1e-4 move is a move.
    s = [0.0, 0.0, 1e-4]
    here, dt, _ = rig([s, None, None], 1.0)
    there, _, _ = rig([s, None, None], 1.0, offset=(1e6, 0.0, -1e6))
    order = ExaggerationOrder("left_arm", 2.0, 0.0, 1.0)
    a, b = exaggerate(here, dt, BODY, order), exaggerate(there, dt, BODY, order)
    assert [f["axis"] for f in a.fallbacks] == [f["axis"] for f in b.fallbacks] == ["y", "z"]
    np.testing.assert_allclose(b.positions - there, a.positions - here, rtol=0, atol=1e-9)
    assert np.ptp(a.positions[:, 1, 0] - here[:, 1, 0]) > 1e-5


def test_the_frame_rate_does_not_change_the_exaggerated_path():
    # The same polynomial sampled at 30 and 120 frames per second over 1 s.
    s = [0.0, 0.2, 0.9, -0.5]
    order = ExaggerationOrder("left_arm", 2.0, 0.0, 1.0)
    a, b, I1, I2, s_e = paper_by_hand(s, 1.0, 2.0)
    for n in (31, 121):
        positions, dt, t = rig([s, None, None], 1.0, n_frames=n)
        result = exaggerate(positions, dt, BODY, order)
        np.testing.assert_allclose(result.positions[:, 1, 0], poly.polyval(t, s_e), atol=1e-9)


# ---------------------------------------------------------------------------
# The thresholds at their boundaries (the fall-back rules of the module docstring)


def test_paper_thresholds_are_strict_and_the_peak_window_is_closed():
    T, B, moving = 1.0, 2.0, np.array([1.0])
    # |I1| exactly at 1e-9 T x travel is not below it: solved (t* = T / 2 inside).
    _, _, reasons = _solve_paper(T, np.array([1e-9]), np.array([1e-9]), B, moving)
    assert list(reasons) == [""]
    _, _, reasons = _solve_paper(T, np.array([0.5]), np.array([1e-9]), B, moving)
    assert list(reasons) == ["peak outside"]  # I2 at the threshold: solved, t* = 1e-9 s
    # t* = I2 / (2 I1) exactly at T / 20 and at T: inside; just beyond either: outside.
    for I1, I2, reason in ((1.0, 0.1, ""), (1.0, 2.0, ""), (1.0, 0.1 * 20 / 20.5, "peak outside"),
                           (1.0, 2.000001, "peak outside")):
        _, _, reasons = _solve_paper(T, np.array([I1]), np.array([I2]), B, moving)
        assert list(reasons) == [reason], (I1, I2)


def test_paper_solution_with_a_zero_I2_warns_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a, b, reasons = _solve_paper(1.0, np.array([1.0, 0.0]), np.array([0.0, 0.0]), 2.0,
                                     np.array([1.0, 0.0]))
    assert list(reasons) == ["no peak", "no peak"]


def test_smooth_extremes_against_a_dense_grid():
    u = np.linspace(0.0, 1.0, 200001)[:, None]
    J1 = np.array([1.0, 1.0, -2.0, 0.3, 0.0, 0.0])
    J2 = np.array([0.5, 0.2, 0.7, -1.1, 1.0, -3.0])  # two lobes, one lobe, ..., J1 = 0 (linear)
    h = u * (1 - u) * (J2 - J1 * u)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        high, low = _smooth_extremes(J1, J2)
    np.testing.assert_allclose(high, h.max(axis=0), atol=1e-9)
    np.testing.assert_allclose(low, h.min(axis=0), atol=1e-9)
    assert high[4] == pytest.approx(0.25) and low[5] == pytest.approx(-0.75)


# ---------------------------------------------------------------------------
# The window and the errors


def test_window_frames_counts_and_clips():
    assert window_frames(100, 0.1, 0.0, 0.2) == (0, 3)  # exactly 3 frames is enough
    assert window_frames(100, 0.1, -1.0, 2.0) == (0, 11)  # a start before the clip is clipped
    assert window_frames(100, 0.1, 9.7, 5.0) == (97, 100)
    with pytest.raises(ValueError) as error:
        window_frames(100, 0.1, 0.5, 0.1)
    assert str(error.value) == ("the window [0.5 s, 0.6 s] holds 2 frame(s) of a 10 s clip "
                                "(100 frames); it needs at least 3")
    with pytest.raises(ValueError, match=r"holds 1 frame\(s\)"):
        window_frames(100, 0.1, 0.0, 0.01)


@pytest.mark.parametrize("start, duration", [(float("nan"), 1.0), (0.0, float("inf")), (0.0, 0.0)])
def test_window_frames_refuses_a_window_that_is_not_one(start, duration):
    with pytest.raises(ValueError, match="finite start and a positive duration"):
        window_frames(100, 0.1, start, duration)


def test_window_frames_of_a_huge_numpy_start_warns_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=r"holds 0 frame\(s\)"):
            window_frames(100, 0.01, np.float64(1e307), np.float64(1e307))


def test_group_errors_name_the_groups_and_the_points():
    positions, dt, _ = rig([[0.0, 1.0], None, None], 1.0)
    body = BodyMap(segments={}, groups={"left_arm": GROUP, "right_arm": GROUP})
    with pytest.raises(ValueError, match="unknown limb group 'tail'; expected one of left_arm, right_arm$"):
        exaggerate(positions, dt, body, ExaggerationOrder("tail", 2.0, 0.0, 1.0))
    for points in ((0,), (0, 2), (0, 1, 7)):
        lonely = BodyMap(segments={}, groups={"left_arm": LimbGroup("left_arm", 0, 0, points, (), ())})
        with pytest.raises(ValueError, match="group 'left_arm' has no points inside positions of 2 points"):
            exaggerate(positions, dt, lonely, ExaggerationOrder("left_arm", 2.0, 0.0, 1.0))


def test_the_largest_magnitude_is_allowed():
    positions, dt, _ = rig([[0.0, 0.0, 1.0], None, None], 1.0)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", MAGNITUDE_LIMIT, 0.0, 1.0))
    assert result.details["solved"][0, 0]
    with pytest.raises(ValueError, match="magnitude must be a positive number up to 100"):
        exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", MAGNITUDE_LIMIT * 1.01, 0.0, 1.0))


def test_segment_stretch_by_hand():
    # A forearm 0.5 units long, 0.75 long in the second frame of the result, and a
    # segment of length 0 (both ends on one point), which reports 1.
    original = np.array([[[0, 0, 0], [0.5, 0, 0]], [[0, 0, 0], [0, 0.5, 0]]], dtype=float)
    positions = np.array([[[0, 0, 0], [0.5, 0, 0]], [[0, 0, 0], [0, 0.75, 0]]], dtype=float)
    body = BodyMap(segments={"left_forearm": Segment("left_forearm", 0, 1),
                             "left_hand": Segment("left_hand", 1, 1)},
                   groups={"left_arm": LimbGroup("left_arm", 0, 1, (0, 1),
                                                 ("left_forearm", "left_hand"), ((0, 1),))})
    result = ExaggerationResult(original=original, positions=positions, frame_time=0.1,
                                order=ExaggerationOrder("left_arm", 2.0, 0.0, 0.1), window=(0, 2),
                                fade=np.ones(2), factor=np.ones_like(original))
    assert segment_stretch(result, body) == {"left_forearm": pytest.approx(1.5), "left_hand": 1.0}


def test_fade_velocities_and_fallbacks_by_hand():
    # A chain root -> elbow -> hand placed away from the origin and rising, the
    # window in the second and third seconds of a 3 s clip. The elbow moves as 0.75 (t - 1)^2 on x over the window
    # [1 s, 3 s]; the hand follows the elbow except on x, where it stays put (its x
    # relative to the root is still: a fall-back on the second point's x).
    T, first, n = 2.0, 30, 91
    dt = 1 / 30
    time = np.arange(n) * dt
    tw = np.clip(time - 1.0, 0.0, None)
    positions = np.zeros((n, 3, 3)) + np.array([5.0, 2.0, -3.0])
    positions[:, 1] += [0.0, 1.0, 0.0]
    positions[:, 1, 0] += 0.75 * tw ** 2
    positions[:, 1, 2] += 0.5 * time  # z moves over the whole clip
    positions[:, 2] = positions[:, 1] + [0.0, 0.5, 0.0]
    positions[:, 2, 0] = 5.0
    positions[:, :, 1] += 0.3 * time[:, None]  # the whole chain rises: nothing moves relative to it
    body = BodyMap(segments={}, groups={"left_arm": LimbGroup("left_arm", 0, 1, (0, 1, 2), (),
                                                               ((0, 1, 2),))})
    B = 3.0
    order = ExaggerationOrder("left_arm", B, 1.0, T)
    result = exaggerate(positions, dt, body, order)
    assert result.window == (first, n) and result.frame_time == dt
    np.testing.assert_allclose(result.times, time)
    assert result.details["points"].tolist() == [1, 2]
    assert {"point": 2, "axis": "x", "reason": "still"} in result.fallbacks
    assert {"point": 1, "axis": "x", "reason": "still"} not in result.fallbacks
    # fade: the median over the solved coordinates of (F - 1) / (B - 1), in [0, 1].
    a, b, _, _, _ = paper_by_hand([0.0, 0.0, 0.75], T, B)
    t = time[first:] - 1.0
    solved = result.details["solved"]
    assert solved.tolist() == [[True, False, True], [False, False, True]]
    z = 0.5 * t  # z at constant velocity: (F - 1) / (B - 1) = 6 t / T - 9 t^2 / T^2
    ratios = np.stack([(b * t + a * t ** 2) / (B - 1), (6 / T) * t - (9 / T ** 2) * t ** 2,
                       (6 / T) * t - (9 / T ** 2) * t ** 2])
    assert np.abs(np.diff(z)).min() > 0
    np.testing.assert_allclose(result.fade[first:], np.clip(np.median(ratios, axis=0), 0, 1), atol=1e-9)
    assert np.all(result.fade[:first] == 0)
    # Velocities relative to the root: the spline's derivative in the window, finite
    # differences outside it (exact here: the motion is linear there), 0 for the root.
    v = result.velocities_original
    assert np.all(v[:, 0] == 0.0)
    np.testing.assert_allclose(v[first:, 1, 0], 1.5 * t, atol=1e-9)
    np.testing.assert_allclose(v[:, 1, 2], 0.5, atol=1e-9)
    np.testing.assert_allclose(v[:first, 1, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(v[:, 1:, 1], 0.0, atol=1e-9)  # y rises with the root
    np.testing.assert_allclose(v[:, 2, 0], np.gradient(5.0 - positions[:, 0, 0], dt), atol=1e-9)
    np.testing.assert_allclose(result.velocities_exaggerated, result.factor * v, atol=1e-12)


def test_stillness_and_segment_thresholds_are_strict():
    # A body 1 unit tall whose child moves exactly 1e-9 units on x in one step: not
    # below 1e-9 x the size, so not still: it is solved.
    positions, dt, _ = rig([None, None, None], 1.0, n_frames=11)
    positions[6:, 1, 0] = 1e-9
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, 1.0))
    assert result.details["solved"][0, 0]
    assert {f["axis"] for f in result.fallbacks} == {"y", "z"}
    # A segment exactly 1e-9 long is too short to measure a stretch on: 1.
    original = np.array([[[0, 0, 0], [1e-9, 0, 0]]])
    moved = np.array([[[0, 0, 0], [3e-9, 0, 0]]])
    stretched = ExaggerationResult(original=original, positions=moved, frame_time=0.1,
                                   order=ExaggerationOrder("left_arm", 2.0, 0.0, 0.1), window=(0, 1),
                                   fade=np.ones(1), factor=np.ones_like(original))
    assert segment_stretch(stretched, BODY) == {"left_forearm": 1.0}


def test_on_an_exact_tie_of_the_two_lobes_the_first_carries_the_peak():
    """A smoothstep move (its velocity symmetric in time) has two lobes of h of the
    same size, up to rounding; one frame moved by a few last bits makes them equal
    exactly. Then, as on the larger-lobe rule's side ``>=``, the first lobe (where
    h > 0) carries B: the factor rises above 1 first and falls below it after."""
    order = ExaggerationOrder("left_arm", magnitude=2.0, start=0.0, duration=1.0, smooth=True)
    positions, dt, t = rig([[0, 0, 3, -2], None, None], 1.0, n_frames=11)
    start = positions[3, 1, 0]
    tied = None
    for bits in range(400):
        for sign in (1, -1):
            nudged = positions.copy()
            nudged[3, 1, 0] = start + sign * bits * np.spacing(start)
            result = exaggerate(nudged, dt, BODY, order)
            high, low = _smooth_extremes(result.details["J1"][:1], result.details["J2"][:1])
            if high[0] == -low[0]:
                tied = result
                break
        if tied is not None:
            break
    assert tied is not None, "no move found whose lobes tie exactly"
    factor = tied.factor[:11, 1, 0]
    assert tied.details["lam"][0] > 0
    assert (factor[1:5] > 1).all() and (factor[6:10] < 1).all(), factor
    assert factor.max() == pytest.approx(2.0, abs=0.01)


@pytest.mark.parametrize("n_frames, magnitude", [(7, 1.75), (7, 1.8125), (7, 0.25), (7, 0.28125)])
def test_the_fade_stays_within_0_and_1_where_rounding_lifts_the_peak(n_frames, magnitude):
    """A constant-speed move, the paper's parabola peaking on a frame (t* = T / 3):
    there (F - 1) / (B - 1) is 1 in exact arithmetic and rounds one or two last
    bits above it with these magnitudes (exact in binary); the fade is a weight in
    [0, 1] all the same."""
    positions, dt, t = rig([[0, 1.0], None, None], 1.0, n_frames=n_frames)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", magnitude=magnitude, start=0.0,
                                                              duration=1.0, smooth=False))
    ratio = (result.factor[:, 1, 0] - 1) / (magnitude - 1)
    assert ratio.max() > 1.0  # the rounding this case is about
    assert result.fade.max() == 1.0 and result.fade.min() >= 0.0


def test_a_departure_exactly_at_the_limit_is_kept():
    """The overshoot fall-back takes a coordinate that departs by MORE than
    2 x max(|B - 1|, 0.5) extents. x = u - alpha u^2 with alpha just under the
    boundary (found by halving, 41 frames), then two frames moved by a few last bits
    until the departure is exactly the limit: kept there, and one more last bit of one
    frame that departs further falls back. The departure is read off the result: the
    root and the joint start at x = 0, so the result's x is the exaggerated
    trajectory itself."""
    B, n_frames = 2.0, 41
    order = ExaggerationOrder("left_arm", B, 0.0, 1.0)

    def run(positions):
        result = exaggerate(positions, dt, BODY, order)
        falls_back = any(f["reason"] == "overshoot" for f in result.fallbacks if f["axis"] == "x")
        first, stop = result.window
        s = positions[first:stop, 1, 0]
        departure = np.abs(result.positions[first:stop, 1, 0] - s).max()
        return falls_back, departure, 2.0 * max(abs(B - 1), 0.5) * np.ptp(s)

    low, high = 0.614, 0.625  # departures of 1.5 and 2.56 extents (the tests above)
    for _ in range(60):
        middle = (low + high) / 2
        positions, dt, _ = rig([[0.0, 1.0, -middle], None, None], 1.0, n_frames=n_frames)
        low, high = (low, middle) if run(positions)[0] else (middle, high)
    base, dt, _ = rig([[0.0, 1.0, -low], None, None], 1.0, n_frames=n_frames)
    rng = np.random.default_rng(3)
    on_the_line = None
    for _ in range(4000):
        positions = base.copy()
        for frame in rng.choice(np.arange(5, 38), size=2, replace=False):
            positions[frame, 1, 0] += int(rng.integers(-20, 21)) * np.spacing(positions[frame, 1, 0])
        falls_back, departure, limit = run(positions)
        if not falls_back and departure == limit:
            on_the_line = positions
            break
    assert on_the_line is not None, "no trajectory found exactly on the limit"
    further = []
    for frame in range(5, 38):
        for direction in (1.0, -1.0):
            positions = on_the_line.copy()
            positions[frame, 1, 0] += direction * np.spacing(positions[frame, 1, 0])
            falls_back, departure, limit = run(positions)
            if falls_back or departure > limit:
                further.append(falls_back)
    assert further and all(further)  # past the line, the coordinate falls back


def test_the_smooth_variant_cannot_overshoot():
    """Why the overshoot fall-back never takes a smooth coordinate: with
    w = F - 1 = lam h(u), |w| <= |B - 1|, w one-signed and one-humped between
    u = 0, the sign change and u = 1, and integral w v = 0, integration by parts
    bounds the departure |integral_0^t w v| by |B - 1| x the range of the spline
    the method integrates; a not-a-knot cubic spline on equally spaced frames
    spans at most 1.972 times its samples' range (its Lebesgue constant, the
    largest sum of |cardinal splines|, computed here for 2 to 80 frames), so the
    departure stays under 2 |B - 1| extents, the fall-back's limit. Checked on
    random moves too: their departure stays within |B - 1| x 1.972 extents."""
    from scipy.interpolate import CubicSpline

    for n_frames in range(2, 81):
        knots = np.arange(n_frames, dtype=float)
        dense = np.linspace(0.0, n_frames - 1.0, 30 * n_frames)
        lebesgue = np.abs(CubicSpline(knots, np.eye(n_frames), axis=0)(dense)).sum(axis=1).max()
        assert lebesgue < 1.972, (n_frames, lebesgue)
    rng = np.random.default_rng(11)
    for _ in range(60):
        n_frames = int(rng.integers(6, 60))
        B = float(rng.choice([rng.uniform(1.1, 4.0), rng.uniform(0.2, 0.9)]))
        t = np.linspace(0.0, 1.0, n_frames)
        positions = np.zeros((n_frames, 2, 3))
        positions[:, 1, 1] = 1.0
        positions[:, 1, 0] = np.cumsum(rng.normal(size=n_frames)) * 0.1  # a jittery walk: no shape favoured
        positions[:, 1, 0] -= positions[0, 1, 0]
        result = exaggerate(positions, t[1] - t[0], BODY,
                            ExaggerationOrder("left_arm", B, 0.0, 1.0, smooth=True))
        assert "overshoot" not in {f["reason"] for f in result.fallbacks}
        first, stop = result.window
        s = positions[first:stop, 1, 0]
        departure = np.abs(result.positions[first:stop, 1, 0] - s).max()
        assert departure <= abs(B - 1) * 1.972 * np.ptp(s) + 1e-12


@pytest.mark.parametrize("n_frames", [11, 21, 41, 101, 401])
def test_a_move_out_and_back_peaks_exactly_at_b(n_frames):
    """x = 4 u (1 - u): out and back, its halves mirrored, so J1 = 0 and J2 = -1/15 by
    hand (J1 is rounding noise in the method). h = J2 u (1 - u) has one lobe, -1/60 at
    u = 1/2, a frame here: F there is exactly B, and nowhere more than B."""
    positions, dt, t = rig([[0, 4, -4], None, None], 1.0, n_frames=n_frames)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", 2.0, 0.0, 1.0, smooth=True))
    assert result.details["J2"][0] == pytest.approx(-1 / 15, rel=1e-9)
    assert abs(result.details["J1"][0]) < 1e-15
    factor = result.factor[:, 1, 0]
    assert factor[n_frames // 2] == pytest.approx(2.0, rel=1e-9)
    assert factor.max() <= 2.0 + 1e-9


def test_the_smooth_cubic_s_extremes_match_a_dense_grid():
    """Max and min of h(u) = u (1 - u) (J2 - J1 u) on [0, 1] against h on a million
    points, for J1 from 0 to far beside J2 in size and both signs."""
    u = np.linspace(0.0, 1.0, 1_000_001)
    rng = np.random.default_rng(2)
    cases = [(0.0, 1.0), (1e-17, -1.0), (-3e-16, 0.5), (1.0, 0.0), (2.0, 1.0), (1.0, -1.0)]
    cases += [(float(a) * 10.0 ** float(e), float(b)) for a, e, b in
              zip(rng.normal(size=20), rng.uniform(-18, 2, size=20), rng.normal(size=20))]
    for J1, J2 in cases:
        h = u * (1 - u) * (J2 - J1 * u)
        high, low = _smooth_extremes(np.array([J1]), np.array([J2]))
        size = max(abs(h).max(), 1e-300)
        assert high[0] == pytest.approx(max(h.max(), 0.0), abs=1e-9 * size), (J1, J2)
        assert low[0] == pytest.approx(min(h.min(), 0.0), abs=1e-9 * size), (J1, J2)
        assert high[0] >= h.max() - 1e-15 * size and low[0] <= h.min() + 1e-15 * size  # no grid point beyond


@pytest.mark.parametrize("B", [2.0, 3.0, 0.5])
def test_the_fade_of_a_constant_speed_move_by_hand(B):
    """Constant speed: I1 = v T^2 / 2 and I2 = v T^3 / 3 give the paper's
    F - 1 = (B - 1)(6 u - 9 u^2), so the fade, (F - 1) / (B - 1) within [0, 1], is
    6 u - 9 u^2 clipped, whatever B (B = 2 included)."""
    positions, dt, t = rig([[0, 1.0], None, None], 1.0, n_frames=61)
    result = exaggerate(positions, dt, BODY, ExaggerationOrder("left_arm", B, 0.0, 1.0, smooth=False))
    first, stop = result.window
    u = t[first:stop] / t[stop - 1]
    np.testing.assert_allclose(result.fade[first:stop], np.clip(6 * u - 9 * u ** 2, 0.0, 1.0), atol=1e-9)
    assert result.fade.max() == pytest.approx(1.0)
