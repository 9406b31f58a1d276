"""The Cartoon Animation Filter on a group and window."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.exaggeration.caf import cartoon_filter, dominant_frequency
from workbench.exaggeration.velocity import ExaggerationOrder
from workbench.motion.bodymap import BodyMap, LimbGroup

from .test_velocity import BODY, FRAME_TIME, GROUPS, SKELETON, moving_positions


def swinging_point(frequency=1.0, n_frames=300, dt=1 / 100):
    t = np.arange(n_frames) * dt
    positions = np.zeros((n_frames, 2, 3))
    positions[:, 1, 0] = np.sin(2 * np.pi * frequency * t)
    positions[:, 1, 1] = 1.0
    group = LimbGroup("left_arm", 0, 1, (0, 1), (), ((0, 1),))
    return positions, dt, BodyMap(segments={}, groups={"left_arm": group})


def test_dominant_frequency():
    t = np.arange(400) / 100
    x = np.stack([np.sin(2 * np.pi * 2.0 * t), 0.3 * np.sin(2 * np.pi * 5.0 * t) + t], axis=1)
    assert dominant_frequency(x, 0.01) == pytest.approx(2.0, abs=0.25)
    assert dominant_frequency(np.ones((50, 3)), 0.01) == 0.0


def test_sinusoid_gain_matches_the_formula():
    positions, dt, bmap = swinging_point()
    order = ExaggerationOrder("left_arm", 1.0, 0.0, 3.0)
    result = cartoon_filter(positions, dt, bmap, order, amplitude=1.0)
    # sigma w = sqrt(2): the gain is 1 + A * 2 / e in the middle of the window.
    assert result.details["frequency"] == pytest.approx(1.0, abs=0.34)
    sigma, w = result.details["sigma"], 2 * np.pi * result.details["frequency"]
    expected = 1 + (sigma * 2 * np.pi) ** 2 * np.exp(-(sigma * 2 * np.pi) ** 2 / 2)
    middle = slice(120, 180)
    ratio = np.abs(result.positions[middle, 1, 0]).max() / np.abs(positions[middle, 1, 0]).max()
    assert ratio == pytest.approx(expected, rel=0.03)
    assert ratio > 1.5
    assert result.method == "caf" and w > 0


@pytest.mark.parametrize("group", GROUPS)
def test_window_group_and_edges(group):
    positions = moving_positions(5)
    order = ExaggerationOrder(group, 3.0, 0.3, 1.0)
    result = cartoon_filter(positions, FRAME_TIME, BODY, order, amplitude=2.0)
    first, stop = result.window
    np.testing.assert_array_equal(result.positions[:first], positions[:first])
    np.testing.assert_array_equal(result.positions[stop:], positions[stop:])
    others = np.setdiff1d(np.arange(SKELETON.n_points), BODY.groups[group].points)
    np.testing.assert_array_equal(result.positions[:, others], positions[:, others])
    np.testing.assert_allclose(result.positions[first], positions[first], atol=1e-12)
    np.testing.assert_allclose(result.positions[stop - 1], positions[stop - 1], atol=1e-12)
    assert result.frames_changed > 0
    assert result.fade.max() == pytest.approx(1.0) and result.fade[first] == 0.0


def test_zero_amplitude_and_still_motion():
    positions = moving_positions(1)
    result = cartoon_filter(positions, FRAME_TIME, BODY, ExaggerationOrder("left_leg", 1, 0, 1), amplitude=0.0)
    np.testing.assert_array_equal(result.positions, positions)
    still = np.repeat(positions[:1], 40, axis=0)
    result = cartoon_filter(still, FRAME_TIME, BODY, ExaggerationOrder("left_leg", 1, 0, 1), amplitude=1.0)
    assert result.fallbacks and result.fallbacks[0]["reason"] == "still"
    np.testing.assert_array_equal(result.positions, still)
