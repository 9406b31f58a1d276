"""The section 4.2 measurement on recordings small enough to work out by hand:
the rest windows around the order, the gravity interpolated across it, the
trapezoidal integration, the drift correction and the magnitude mapping.

Every expected number below comes from the arithmetic written next to it, not
from the implementation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.capture.measure import (
    STANDARD_GRAVITY, _cumtrapz, _rest_reading, integrate, magnitude_from_displacement, measure,
)
from workbench.capture.recording import BUTTON_A, BUTTON_B, Recording

G = STANDARD_GRAVITY
AT_REST = (0.0, 0.0, 1.0)


def _recording(order_mps2, before, after, rate=1.0, gravity_before=AT_REST,
               gravity_after=AT_REST, button=BUTTON_B, order_gravity=None):
    """``before`` samples at rest reading ``gravity_before``, the order (B held) whose
    hand acceleration is ``order_mps2`` (m, 3) in m/s^2 on top of gravity, then
    ``after`` samples reading ``gravity_after``; one sample every 1 / rate s."""
    order = np.asarray(order_mps2, dtype=float)
    m = order.shape[0]
    if order_gravity is None:
        order_gravity = np.repeat([gravity_before], m, axis=0)
    accel = np.concatenate([np.repeat([gravity_before], before, axis=0).reshape(-1, 3),
                            np.asarray(order_gravity, dtype=float) + order / G,
                            np.repeat([gravity_after], after, axis=0).reshape(-1, 3)])
    buttons = np.zeros(accel.shape[0], dtype=np.int64)
    buttons[before:before + m] = button
    return Recording(t=np.arange(accel.shape[0]) / rate, accel=accel, buttons=buttons, rate=rate)


# x accelerations (m/s^2) of a 4-sample order at 1 s spacing, worked by hand:
#   velocity (trapezoids)  0, (0+2)/2 = 1, 1 + (2-2)/2 = 1, 1 + (-2+0)/2 = 0
#   position               0, (0+1)/2 = 0.5, 0.5 + 1 = 1.5, 1.5 + 0.5 = 2
OUT = [[0, 0, 0], [2, 0, 0], [-2, 0, 0], [0, 0, 0]]


def test_at_one_sample_a_second_the_rest_windows_hold_one_sample():
    # 0.3 s at 1 Hz rounds to no sample; at least one is taken each side, and no more.
    assert measure(_recording(OUT, before=2, after=2)).rest_samples == 2


def test_four_samples_integrate_as_worked_by_hand():
    recording = _recording(OUT, before=1, after=1)
    integration, gravity, rest, window = integrate(recording)
    assert window == (1, 5) and rest == 2
    np.testing.assert_allclose(gravity, AT_REST, atol=1e-15)
    np.testing.assert_allclose(integration.t, [1, 2, 3, 4])
    np.testing.assert_allclose(integration.acceleration, OUT, atol=1e-12)
    np.testing.assert_allclose(integration.velocity[:, 0], [0, 1, 1, 0], atol=1e-12)
    np.testing.assert_allclose(integration.position[:, 0], [0, 0.5, 1.5, 2], atol=1e-12)
    np.testing.assert_allclose(integration.position[:, 1:], 0, atol=1e-12)

    result = measure(recording)
    assert result.displacement_m == pytest.approx(2.0, abs=1e-12)
    assert result.path_length_m == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(result.net_displacement_m, (2, 0, 0), atol=1e-12)
    assert result.window == (1, 5) and result.n_samples == 4
    assert result.duration_s == 4.0
    assert result.rest_samples == 2
    # B = 1 + 4 (1 - 2^(-2 / 0.6)), the docstring's mapping at 2 m
    assert result.magnitude == pytest.approx(1 + 4 * (1 - 2 ** (-2 / 0.6)), rel=1e-12)


def test_the_hand_out_and_back_measures_its_reach_not_its_end():
    # x: +2, -2, -2, +2 m/s^2 -> velocity 0, 1, 1, -1 ... worked by hand below, with
    # y twice x: the distance is sqrt(1 + 4) times the x distance.
    a = np.array([0, 2, 0, -2, 0], dtype=float)    # velocity 0, 1, 2, 1, 0
    #                                                position 0, .5, 2, 3.5, 4
    back = np.array([0, -2, 0, 2, 0], dtype=float)  # then back: 4, 3.5, 2, .5, 0
    x = np.concatenate([a, back[1:]])
    order = np.stack([x, 2 * x, np.zeros_like(x)], axis=1)
    result = measure(_recording(order, before=2, after=2))
    scale = math.sqrt(5)
    assert result.displacement_m == pytest.approx(4 * scale, abs=1e-9)
    assert result.path_length_m == pytest.approx(8 * scale, abs=1e-9)
    np.testing.assert_allclose(result.net_displacement_m, 0, atol=1e-9)
    assert result.n_samples == 9 and result.duration_s == 9.0


def test_a_bias_during_the_order_is_drift_and_removed():
    # OUT plus a constant 1 m/s^2 on x: accelerations 1, 3, -1, 1; trapezoids give the
    # velocity 0, 2, 3, 3; 3 x fraction (0, 1/3, 2/3, 1) removed: 0, 1, 1, 0, OUT's.
    biased = np.array(OUT, dtype=float) + [1.0, 0.0, 0.0]
    integration, _, _, _ = integrate(_recording(biased, before=1, after=1))
    np.testing.assert_allclose(integration.velocity, [[0, 0, 0], [1, 0, 0], [1, 0, 0], [0, 0, 0]],
                               atol=1e-12)
    np.testing.assert_allclose(integration.position[:, 0], [0, 0.5, 1.5, 2], atol=1e-12)
    still = measure(_recording(np.tile([[0.5, -0.25, 1.0]], (6, 1)), before=1, after=1))
    assert still.displacement_m == pytest.approx(0.0, abs=1e-12)


def test_drift_is_removed_on_uneven_sample_times():
    # Samples at t = 0, 1, 3 (a dropped report), bias 1 m/s^2: velocity 0, 1, 3 by
    # trapezoids; fraction of the order's time 0, 1/3, 1; corrected 0, 0, 0.
    accel = np.array([AT_REST] * 3) + np.array([1.0, 0, 0]) / G
    recording = Recording(t=[0.0, 1.0, 3.0], accel=accel, rate=1.0)
    integration, *_ = integrate(recording)
    np.testing.assert_allclose(integration.velocity, 0, atol=1e-12)


def test_gravity_is_interpolated_across_the_order():
    # At rest before: (0, 0, 1) g; after: (0, 0.3, 1) g (the wrist turned while the
    # hand moved). The order reads exactly the interpolated gravity plus the hand:
    # the y reading 0, 0.1, 0.2, 0.3 is all gravity, so only x moves.
    order_gravity = [[0, 0.0, 1], [0, 0.1, 1], [0, 0.2, 1], [0, 0.3, 1]]
    recording = _recording(OUT, before=1, after=1, gravity_after=(0, 0.3, 1),
                           order_gravity=order_gravity)
    integration, gravity, _, _ = integrate(recording)
    np.testing.assert_allclose(integration.acceleration, OUT, atol=1e-12)
    np.testing.assert_allclose(gravity, (0, 0.15, 1), atol=1e-12)
    result = measure(recording)
    np.testing.assert_allclose(result.gravity_g, (0, 0.15, 1), atol=1e-12)
    assert result.displacement_m == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("before, after, expected_rest", [
    (10, 10, 6),    # 0.3 s at 10 Hz: 3 samples each side
    (2, 10, 5),     # only 2 samples before the press
    (10, 1, 4),     # only 1 after the release
    (0, 10, 3),     # pressed from the first sample: gravity from after only
    (10, 0, 3),     # released at the last one: gravity from before only
])
def test_rest_windows_take_up_to_three_tenths_of_a_second_each_side(before, after, expected_rest):
    # Far from the order (beyond 0.3 s) the remote lies on its side, (1, 0, 0) g;
    # the last 3 samples before the press and the first 3 after it lie flat.
    rate = 10.0
    order = np.zeros((8, 3))
    near_before, near_after = min(before, 3), min(after, 3)
    accel = np.concatenate([np.tile([[1.0, 0, 0]], (before - near_before, 1)),
                            np.tile([AT_REST], (near_before, 1)),
                            np.tile([AT_REST], (8, 1)) + order,
                            np.tile([AT_REST], (near_after, 1)),
                            np.tile([[1.0, 0, 0]], (after - near_after, 1))])
    buttons = np.zeros(accel.shape[0], dtype=np.int64)
    buttons[before:before + 8] = BUTTON_B
    recording = Recording(t=np.arange(accel.shape[0]) / rate, accel=accel, buttons=buttons,
                          rate=rate)
    result = measure(recording)
    assert result.rest_samples == expected_rest
    assert result.window == (before, before + 8)
    assert result.duration_s == pytest.approx(0.8)
    np.testing.assert_allclose(result.gravity_g, AT_REST, atol=1e-12)
    assert result.displacement_m == pytest.approx(0.0, abs=1e-12)


def test_gravity_from_one_side_when_the_other_has_no_rest():
    # Pressed from the first sample: the reading after the release, (0, 0.2, 1) g, is
    # gravity over the whole order; the order reads exactly it plus the hand.
    order = np.array(OUT, dtype=float)
    start = _recording(order, before=0, after=1, gravity_before=(0, 0.2, 1),
                       gravity_after=(0, 0.2, 1))
    result = measure(start)
    np.testing.assert_allclose(result.gravity_g, (0, 0.2, 1), atol=1e-12)
    assert result.rest_samples == 1
    assert result.displacement_m == pytest.approx(2.0, abs=1e-9)
    end = _recording(order, before=1, after=0, gravity_before=(0, 0.2, 1))
    result = measure(end)
    np.testing.assert_allclose(result.gravity_g, (0, 0.2, 1), atol=1e-12)
    assert result.rest_samples == 1
    assert result.displacement_m == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("n, edge", [(200, 3), (20, 2), (5, 1), (3, 1)])
def test_held_over_the_whole_file_uses_its_first_and_last_samples(n, edge):
    # B held over the whole file (or no buttons): the first and last
    # max(1, min(3, n // 10)) samples stand in for rest. They read (0, 0, 1) g at the
    # start and (0, 0.2, 1) g at the end; everything between reads (0, 0, 2) g.
    rate = 10.0
    accel = np.tile([[0.0, 0.0, 2.0]], (n, 1))
    accel[:edge] = AT_REST
    accel[n - edge:] = (0, 0.2, 1)
    for buttons in (np.full(n, BUTTON_B), None):
        recording = Recording(t=np.arange(n) / rate, accel=accel, buttons=buttons, rate=rate)
        result = measure(recording)
        assert result.rest_samples == 2 * edge
        assert result.window == (0, n)
        np.testing.assert_allclose(result.gravity_g, (0, 0.1, 1), atol=1e-12)


def test_the_order_of_another_button():
    # A held over samples 3-6, B over 1-2: measuring A's order ignores B's.
    accel = np.tile([AT_REST], (9, 1))
    accel[3:7, 0] += np.array(OUT)[:, 0] / G
    buttons = np.zeros(9, dtype=np.int64)
    buttons[1:3] = BUTTON_B
    buttons[3:7] = BUTTON_A
    recording = Recording(t=np.arange(9.0), accel=accel, buttons=buttons, rate=1.0)
    result = measure(recording, button=BUTTON_A)
    assert result.window == (3, 7)
    assert result.displacement_m == pytest.approx(2.0, abs=1e-9)
    assert integrate(recording, BUTTON_A)[3] == (3, 7)


def test_an_order_of_three_samples_is_enough_and_two_is_not():
    assert measure(Recording(t=[0, 1, 2], accel=[AT_REST] * 3, rate=1.0)).n_samples == 3
    message = "the order has 2 samples; at least 3 are needed to integrate it"
    with pytest.raises(ValueError, match=message):
        measure(Recording(t=[0, 1], accel=[AT_REST] * 2, rate=1.0))
    # B held over samples 3 and 4 of 8: the order is 2 samples, wherever it starts.
    with pytest.raises(ValueError, match=message):
        measure(_recording(np.zeros((2, 3)), before=3, after=3))
    assert measure(_recording(np.zeros((3, 3)), before=3, after=3)).window == (3, 6)


def test_rest_reading_keeps_the_samples_nearest_the_median():
    assert _rest_reading(np.zeros((0, 3))) is None
    # Five samples, median x = 12: distances 2, 0, 1, 38, 18 -> the 3 (= 0.6 x 5)
    # nearest are 12, 11, 10, whose mean is 11; y and z the same for every sample.
    x = np.array([10.0, 12.0, 11.0, 50.0, 30.0])
    accel = np.stack([x, np.full(5, 2.0), np.full(5, -1.0)], axis=1)
    np.testing.assert_allclose(_rest_reading(accel), (11, 2, -1))
    # Two samples: 0.6 x 2 rounds to 1; both are as far from the median, and the
    # first is kept.
    np.testing.assert_allclose(_rest_reading(np.array([[1.0, 0, 0], [3.0, 0, 0]])), (1, 0, 0))
    # One sample is its own reading.
    np.testing.assert_allclose(_rest_reading(np.array([[0.5, 0.25, 1.0]])), (0.5, 0.25, 1.0))
    # The median and the distances are per sample over all three axes: sample 3 is
    # off in z only, sample 4 in y only; the 3 of 5 kept are the three at (0, 0, 1).
    accel = np.array([AT_REST, AT_REST, AT_REST, [0, 0, 9.0], [0, 7.0, 1]])
    np.testing.assert_allclose(_rest_reading(accel), AT_REST)
    # The median per axis, (0, 5, 5), not of all 15 numbers (5): the three at x = 0 are
    # nearest it, not the two at x = 1.
    accel = np.array([[0.0, 5, 5], [0, 5, 5], [0, 5, 5], [1, 5, 5], [1, 5, 5]])
    np.testing.assert_allclose(_rest_reading(accel), (0, 5, 5))
    # x = 2, 3, 1, -2, 6: median 2, distances 0, 1, 1, 4, 4: 2, 3, 1 kept, mean 2
    # (-2 is as near to minus the median as 2 is to the median: it must not count).
    accel = np.array([[2.0, 0, 0], [3, 0, 0], [1, 0, 0], [-2, 0, 0], [6, 0, 0]])
    np.testing.assert_allclose(_rest_reading(accel), (2, 0, 0))


def test_rest_reading_keeps_the_first_of_samples_as_near_the_median():
    # 20 samples, median 0: the 8 at 0 and 4 of the twelve at +-1 (0.6 x 20 = 12 kept).
    # Of those tied at distance 1 the first four in time are kept: 1, -1, -1, -1, so the
    # mean is -2 / 12.
    x = np.array([1, 0, -1, -1, 0, 0, 0, -1, -1, 1, 1, 1, 1, 0, 1, 0, -1, 0, 0, -1], float)
    accel = np.stack([x, np.zeros(20), np.ones(20)], axis=1)
    np.testing.assert_allclose(_rest_reading(accel), (-2 / 12, 0, 1))


def test_a_rest_window_with_a_knock_ignores_the_knock():
    # 0.3 s at 10 Hz before the press: (0, 0, 1), (0, 0, 1), (0, 0, 4) g (a knock);
    # 0.6 x 3 rounds to 2 samples kept: the two at rest. After: 3 samples at rest.
    rate = 10.0
    accel = np.tile([AT_REST], (14, 1))
    accel[2, 2] = 4.0
    buttons = np.zeros(14, dtype=np.int64)
    buttons[3:11] = BUTTON_B
    recording = Recording(t=np.arange(14) / rate, accel=accel, buttons=buttons, rate=rate)
    result = measure(recording)
    np.testing.assert_allclose(result.gravity_g, AT_REST, atol=1e-12)
    assert result.displacement_m == pytest.approx(0.0, abs=1e-12)


def test_cumulative_trapezoid_on_uneven_times():
    # t = 0, 1, 3; values 0, 2, 4 and 1, 1, 1: areas 1 and 6 (2 s x mean 3), 1 and 2.
    values = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]])
    np.testing.assert_allclose(_cumtrapz(values, np.array([0.0, 1.0, 3.0])),
                               [[0, 0], [1, 1], [7, 3]])


@pytest.mark.parametrize("metres, expected", [
    (0.0, 1.0),
    (0.3, 1 + 4 * (1 - 1 / math.sqrt(2))),   # half a swing: 2^-0.5 left
    (0.6, 3.0),                              # a full swing
    (1.2, 4.0),                              # two: 1 + 4 (1 - 1/4)
])
def test_magnitude_at_worked_out_sizes(metres, expected):
    assert magnitude_from_displacement(metres) == pytest.approx(expected, rel=1e-12)


def test_magnitude_refuses_what_is_not_a_size():
    for bad in (-1e-9, float("nan"), float("inf"), float("-inf")):
        with pytest.raises(ValueError, match="finite, non-negative number of metres"):
            magnitude_from_displacement(bad)


def test_measurement_to_json_holds_lists():
    result = measure(_recording(OUT, before=1, after=1))
    data = result.to_json()
    assert data["window"] == [1, 5]
    assert data["net_displacement_m"] == pytest.approx([2, 0, 0], abs=1e-12)
    assert data["gravity_g"] == pytest.approx(list(AT_REST), abs=1e-15)
    assert data["n_samples"] == 4 and data["rest_samples"] == 2
    assert data["displacement_m"] == pytest.approx(2.0, abs=1e-12)
