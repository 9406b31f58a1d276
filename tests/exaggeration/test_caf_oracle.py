"""The Cartoon Animation Filter pinned on analytic signals.

For x(t) = sin(w t) the filter x - A sigma^2 (x conv G''_sigma) is exactly
sin(w t) (1 + A (sigma w)^2 exp(-(sigma w)^2 / 2)), and with the width
sigma = sqrt(2) / w the gain is 1 + 2 A / e. The expected values below come from
those closed forms and from numbers worked out by hand, never from the
implementation's own sigma.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.exaggeration.caf import _taper, cartoon_filter, dominant_frequency
from workbench.exaggeration.velocity import ExaggerationOrder
from workbench.motion.bodymap import BodyMap, LimbGroup

DT = 0.01            # 100 frames per second
ROOT_SPEED = 0.5     # the group's root drifts along x: the filter must work relative to it


def arm(frequency: float, n_frames: int, amplitude: float = 1.0):
    """A root moving at constant speed and one point swinging sin(2 pi f t) around it."""
    t = np.arange(n_frames) * DT
    positions = np.zeros((n_frames, 2, 3))
    positions[:, 0, 0] = ROOT_SPEED * t
    positions[:, 0, 1] = 1.0
    positions[:, 1] = positions[:, 0]
    positions[:, 1, 0] += amplitude * np.sin(2 * np.pi * frequency * t)
    positions[:, 1, 2] = 0.3
    group = LimbGroup("left_arm", 0, 1, (0, 1), (), ((0, 1),))
    return t, positions, BodyMap(segments={}, groups={"left_arm": group})


def test_width_is_sqrt2_over_omega_and_the_gain_is_1_plus_2a_over_e():
    # A 1 Hz swing, window 1 s .. 4 s (300 frames: 1 Hz is an exact FFT bin), the
    # clip running 1 s past both ends so no padding enters the window.
    t, positions, bmap = arm(1.0, 500)
    order = ExaggerationOrder("left_arm", 3.0, 1.0, 2.99)
    for amplitude in (1.0, 0.5, 2.0):
        result = cartoon_filter(positions, DT, bmap, order, amplitude=amplitude)
        assert result.window == (100, 400)
        assert result.details["frequency"] == pytest.approx(1.0, abs=1e-12)
        assert result.details["sigma"] == pytest.approx(np.sqrt(2) / (2 * np.pi), rel=1e-9)
        assert result.details["amplitude"] == amplitude
        gain = 1 + 2 * amplitude / np.e
        middle = slice(200, 300)       # where the taper is 1
        swing = result.positions[middle, 1, 0] - result.positions[middle, 0, 0]
        np.testing.assert_allclose(swing, gain * np.sin(2 * np.pi * t[middle]), atol=2e-3)
        # The root does not move, nor (up to the truncated kernel's sum, 1e-3 of the
        # offset) do the other two coordinates.
        np.testing.assert_array_equal(result.positions[:, 0], positions[:, 0])
        np.testing.assert_allclose(result.positions[:, 1, 1:], positions[:, 1, 1:],
                                   rtol=1e-3 * amplitude)
        # Velocities relative to the root: 2 pi cos(2 pi t), times the gain inside
        # (central differences of a sinusoid: times sin(w dt) / (w dt)).
        w_dt = 2 * np.pi * DT
        expected_v = 2 * np.pi * np.cos(2 * np.pi * t[middle]) * np.sin(w_dt) / w_dt
        np.testing.assert_allclose(result.velocities_original[middle, 1, 0], expected_v, atol=1e-9)
        np.testing.assert_allclose(result.velocities_exaggerated[middle, 1, 0], gain * expected_v,
                                   atol=2e-2)
        np.testing.assert_allclose(result.velocities_original[:, 0], 0.0, atol=1e-12)
        np.testing.assert_allclose(result.velocities_original[:, 1, 1:], 0.0, atol=1e-12)


def test_taper_ramps_over_twice_sigma():
    t, positions, bmap = arm(1.0, 500)
    result = cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 1.0, 2.99))
    # sigma = 22.5 frames: the ramps are round(2 sigma) = 45 frames long.
    fade = result.fade
    assert fade[:100].max() == 0.0 and fade[400:].max() == 0.0
    assert fade[100] == 0.0 and fade[399] == 0.0
    assert fade[144] < 1.0 and fade[145] == 1.0 and fade[354] == 1.0 and fade[355] < 1.0
    # Smoothstep: half way up the ramp it is exactly one half.
    assert fade[100 + 22] == pytest.approx(3 * (22 / 45) ** 2 - 2 * (22 / 45) ** 3)
    assert result.factor.shape == positions.shape and np.all(result.factor == 1.0)
    assert result.frame_time == DT and result.method == "caf" and result.fallbacks == []
    assert result.details["amplitude"] == 1.0      # the default A
    assert result.order.group == "left_arm"
    assert result.details["points"].tolist() == [1]
    np.testing.assert_array_equal(result.original, positions)


def test_short_window_ramp_is_a_quarter_of_it():
    # 40 frames at 2.5 Hz (an exact bin): sigma = sqrt(2) / (2 pi 2.5 0.01) = 9.003
    # frames, below the n / 4 = 10 clamp; 2 sigma = 18 > 10, so the ramps are 10 frames.
    t, positions, bmap = arm(2.5, 200)
    result = cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 0.8, 0.39))
    assert result.window == (80, 120)
    assert result.details["sigma"] == pytest.approx(np.sqrt(2) / (2 * np.pi * 2.5), rel=1e-9)
    fade = result.fade
    assert fade[89] < 1.0 and fade[90] == 1.0 and fade[109] == 1.0 and fade[110] < 1.0


def test_width_at_least_one_frame():
    # 25 Hz at 100 frames per second (an exact bin of the 2 s window): sqrt(2) / omega
    # = 0.9 frames, raised to one frame. (The other clamp, n / 4 frames, cannot bind:
    # the lowest frequency the window resolves gives sqrt(2) n / (2 pi) = 0.225 n.)
    t, positions, bmap = arm(25.0, 400)
    result = cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 1.0, 1.99))
    assert result.window == (100, 300)
    assert result.details["frequency"] == pytest.approx(25.0)
    assert result.details["sigma"] == pytest.approx(DT)


def test_taper_values_worked_out_by_hand():
    # smoothstep s^2 (3 - 2 s) of min(r, n - 1 - r) / ramp, ramp 4, n 12.
    expected = [0, 0.15625, 0.5, 0.84375, 1, 1, 1, 1, 0.84375, 0.5, 0.15625, 0]
    np.testing.assert_allclose(_taper(12, 4), expected, atol=1e-15)
    np.testing.assert_array_equal(_taper(5, 0), np.ones(5))
    np.testing.assert_allclose(_taper(5, 1), [0, 1, 1, 1, 0])


def test_dominant_frequency_on_exact_bins():
    t = np.arange(200) * DT
    # 3 Hz, with a larger but slower trend and offset that the detrending removes.
    x = np.stack([np.sin(2 * np.pi * 3.0 * t) + 5 * t + 2, 0.2 * np.cos(2 * np.pi * 7.0 * t)], axis=1)
    assert dominant_frequency(x, DT) == 3.0
    assert dominant_frequency(x[:, 1:], DT) == 7.0
    assert dominant_frequency(x, 2 * DT) == 1.5
    assert dominant_frequency(5 * t[:, None] + 1, DT) == 0.0      # a pure trend: nothing swings
    assert dominant_frequency(x[:3], DT) == 0.0                    # too short to tell
    # A faint swing still has its frequency; a wiggle at the rounding level of a large
    # offset (Hann-windowed power (a n / 4)^2 against 1e-20 times the offset squared) is still.
    assert dominant_frequency(1e-3 * x[:, :1] - 2e-3, DT) == 3.0
    wiggle = np.sin(2 * np.pi * 3.0 * t)[:, None]
    assert dominant_frequency(100 + 1e-10 * wiggle, DT) == 0.0     # 2.5e-17 < 1e-16
    assert dominant_frequency(100 + 1e-9 * wiggle, DT) == 3.0      # 2.5e-15 > 1e-16


def test_still_group_is_reported_and_unchanged():
    t, positions, bmap = arm(1.0, 300, amplitude=0.0)
    result = cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 0.5, 1.5))
    assert result.fallbacks == [{"point": 0, "axis": "xyz", "reason": "still"}]
    np.testing.assert_array_equal(result.positions, positions)
    assert result.details["sigma"] == 0.0 and result.fade.max() == 0.0


@pytest.mark.parametrize("bad, words", [
    (np.zeros((10, 2)), r"shape \(F, P, 3\), got \(10, 2\)"),
    (np.zeros((10, 2, 2)), r"shape \(F, P, 3\)"),
])
def test_bad_positions_say_what(bad, words):
    _, _, bmap = arm(1.0, 10)
    with pytest.raises(ValueError, match=words):
        cartoon_filter(bad, DT, bmap, ExaggerationOrder("left_arm", 3.0, 0.0, 0.05))


def test_non_finite_amplitude_is_refused():
    _, positions, bmap = arm(1.0, 50)
    with pytest.raises(ValueError, match="amplitude must be finite, got nan"):
        cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 0.0, 0.3),
                       amplitude=float("nan"))


def test_dominant_frequency_of_a_four_frame_window_by_hand():
    # x = 0, 1, 0, -1: minus its trend (slope -0.4 per frame) -0.6, 0.8, 0.2, -0.4; times
    # the Hann window (0, 0.75, 0.75, 0): 0, 0.6, 0.15, 0. Bin 1 has |-0.15 - 0.6i|^2 =
    # 0.3825, bin 2 |-0.45|^2 = 0.2025: bin 1, 1 / (4 x 0.1 s) = 2.5 Hz.
    assert dominant_frequency(np.array([[0.0], [1.0], [0.0], [-1.0]]), 0.1) == 2.5
    assert dominant_frequency(np.array([[0.0], [1.0], [0.0]]), 0.1) == 0.0  # too short to tell


def test_dominant_frequency_sums_the_power_of_the_coordinates():
    # x: amplitude 1 at 2 cycles per window; y and z: amplitude 0.75 at 6 cycles. Summed
    # power: 1 against 2 x 0.75^2 = 1.125, so 6 cycles win (a sum of |X|^3 would
    # give 1 against 0.84 and pick 2).
    n = 64
    u = np.arange(n) / n
    x = np.column_stack([np.cos(2 * np.pi * 2 * u), 0.75 * np.cos(2 * np.pi * 6 * u),
                         0.75 * np.sin(2 * np.pi * 6 * u + 0.3)])
    assert dominant_frequency(x, DT) == pytest.approx(6 / (n * DT))
    assert dominant_frequency(x[:, :1], DT) == pytest.approx(2 / (n * DT))


def test_stillness_threshold_is_1e_20_times_the_unit_square():
    # Summed power (mean and trend removed, Hann window) of a small swing, scaled so that
    # it is 1.5e-20: above 1e-20 x max(1, max|x|^2) = 1e-20, so it moves.
    n = 32
    u = np.arange(n) / n
    x = np.cos(2 * np.pi * 3 * u)[:, None]
    t = np.arange(n) - (n - 1) / 2
    d = x - x.mean() - ((t[:, None] * (x - x.mean())).sum() / (t ** 2).sum()) * t[:, None]
    power = (np.abs(np.fft.rfft(d * np.hanning(n)[:, None], axis=0)) ** 2).sum(axis=1)[1:].max()
    small = x * np.sqrt(1.5e-20 / power)
    assert dominant_frequency(small, DT) == pytest.approx(3 / (n * DT))
    assert dominant_frequency(small * np.sqrt(0.5 / 1.5), DT) == 0.0  # 0.5e-20: still


@pytest.mark.parametrize("n, expected", [
    (6, [0, 1, 1, 1, 1, 0]),                      # ramp min(6 // 4, 2 sigma) = 1 frame
    (10, [0, 0.5, 1, 1, 1, 1, 1, 1, 0.5, 0]),     # ramp 10 // 4 = 2 frames: smoothstep(1/2)
])
def test_taper_of_short_windows_by_hand(n, expected):
    # A 1 Hz swing at 100 frames per second: sigma = 22.5 frames, far above n / 4.
    _, positions, bmap = arm(1.0, 200)
    result = cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 0.5, (n - 1) * DT))
    first, stop = result.window
    assert stop - first == n
    np.testing.assert_allclose(result.fade[first:stop], expected, atol=1e-12)


def test_at_the_clip_start_the_filter_sees_the_first_frame_held():
    # The same swing with 100 copies of its first frame put before it: the window at the
    # clip's start comes out as the window 100 frames later in the longer clip.
    _, positions, bmap = arm(1.5, 300)
    held = np.concatenate([np.repeat(positions[:1], 100, axis=0), positions])
    a = cartoon_filter(positions, DT, bmap, ExaggerationOrder("left_arm", 3.0, 0.0, 1.5))
    b = cartoon_filter(held, DT, bmap, ExaggerationOrder("left_arm", 3.0, 1.0, 1.5))
    assert a.details["frequency"] == b.details["frequency"] > 0
    first, stop = a.window
    np.testing.assert_allclose(a.positions[first:stop], b.positions[first + 100:stop + 100], atol=1e-9)
    assert np.abs(a.positions - positions).max() > 1e-3


def _windowed_peak_power(x: np.ndarray) -> float:
    """The largest power of x (n, K) with its mean and linear trend removed and a
    Hann window applied, the constant term left out: what the stillness test
    compares (written out from the docstring of ``dominant_frequency``)."""
    t = np.arange(len(x)) - (len(x) - 1) / 2.0
    t = t - t.mean()
    centred = x - x.mean(axis=0)
    detrended = centred - ((t[:, None] * centred).sum(axis=0) / (t ** 2).sum()) * t[:, None]
    power = (np.abs(np.fft.rfft(detrended * np.hanning(len(x))[:, None], axis=0)) ** 2).sum(axis=1)
    power[0] = 0.0
    return float(power.max())


def test_a_motion_whose_power_is_exactly_the_stillness_line_counts_as_still():
    """Nothing moves unless the peak power is MORE than 1e-20 x max(1, max |x|^2): at
    exactly 1e-20 (a signal smaller than 1, so the line is 1e-20 itself) the answer is
    0 Hz, one step of one sample above it the 5-cycle wave's 7.8125 Hz."""
    n, line = 64, 1e-20
    t = np.arange(n)
    pattern = np.stack([np.sin(2 * np.pi * 5 * t / n), 0.5 * np.cos(2 * np.pi * 5 * t / n)], axis=1)
    low, high = 0.9, 1.1
    low, high = low * np.sqrt(line / _windowed_peak_power(pattern)), high * np.sqrt(line / _windowed_peak_power(pattern))
    for _ in range(200):  # the largest scale whose power is below the line
        middle = (low + high) / 2
        low, high = (middle, high) if _windowed_peak_power(middle * pattern) < line else (low, middle)
    below = low * pattern
    # one sample moved in steps of about a tenth of the power's last bit, up to the line
    nudge = np.zeros_like(below)
    nudge[3, 1] = 1e-22
    slope = (_windowed_peak_power(below + nudge) - _windowed_peak_power(below)) / 1e-22
    step = np.sign(slope) * 0.1 * np.spacing(line) / abs(slope)
    at_line = above = None
    for index in range(2000):
        x = below.copy()
        x[3, 1] += index * step
        power = _windowed_peak_power(x)
        if power == line:
            at_line = x
        elif power > line:
            above = x
            break
    assert at_line is not None and above is not None, "no signal found exactly on the line"
    assert np.abs(at_line).max() < 1.0
    assert dominant_frequency(at_line, DT) == 0.0
    assert dominant_frequency(above, DT) == pytest.approx(5 / (n * DT))
