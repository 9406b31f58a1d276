"""A performance: timed orders applied to a clip by the documented rule."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.pipeline.orders import (
    MIN_WINDOW_FRAMES, Performance, TimedOrder, combine_results, fit_to_clip,
)
from workbench.exaggeration.velocity import ExaggerationOrder, exaggerate
from workbench.motion.bodymap import body_map
from workbench.motion.sample_clips import standard_skeleton

from tests.exaggeration.test_velocity import moving_positions

SKELETON = standard_skeleton()
BODY = body_map(SKELETON)
FRAME_TIME = 1 / 30


def _points(group):
    return sorted({int(p) for chain in BODY.groups[group].chains for p in chain})


@pytest.fixture(scope="module")
def clip():
    return moving_positions(3, n_frames=90)


def test_one_order_is_the_plain_exaggeration(clip):
    performance = Performance(clip, FRAME_TIME, BODY)
    order = performance.add(TimedOrder("circle", "right_arm", 2.5, 0.5, 1.0))
    expected = exaggerate(clip, FRAME_TIME, BODY, ExaggerationOrder("right_arm", 2.5, 0.5, 1.0))
    np.testing.assert_allclose(performance.positions, expected.positions)
    assert order.start == 0.5 and performance.orders == [order]
    assert not np.allclose(performance.positions, clip)


def test_orders_on_different_groups_compose(clip):
    performance = Performance(clip, FRAME_TIME, BODY)
    performance.add(TimedOrder("a", "right_arm", 2.5, 0.3, 1.0))
    performance.add(TimedOrder("b", "left_leg", 2.0, 0.6, 1.0))
    arm = exaggerate(clip, FRAME_TIME, BODY, ExaggerationOrder("right_arm", 2.5, 0.3, 1.0)).positions
    leg = exaggerate(clip, FRAME_TIME, BODY, ExaggerationOrder("left_leg", 2.0, 0.6, 1.0)).positions
    shown = performance.positions
    right, left = _points("right_arm"), _points("left_leg")
    assert not set(right) & set(left)
    np.testing.assert_allclose(shown[:, right], arm[:, right], atol=1e-9)
    np.testing.assert_allclose(shown[:, left], leg[:, left], atol=1e-9)


def test_overlapping_orders_on_one_group_compound_and_stay_continuous(clip):
    performance = Performance(clip, FRAME_TIME, BODY)
    performance.add(TimedOrder("a", "right_arm", 2.0, 0.3, 1.2))
    first = performance.positions.copy()
    performance.add(TimedOrder("b", "right_arm", 2.0, 0.9, 1.2))
    again = exaggerate(first, FRAME_TIME, BODY, ExaggerationOrder("right_arm", 2.0, 0.9, 1.2)).positions
    np.testing.assert_allclose(performance.positions, again)
    # no jump at either end of the later window: frame-to-frame steps stay of the clip's size
    steps = np.linalg.norm(np.diff(performance.positions, axis=0), axis=-1).max()
    assert steps < 10 * np.linalg.norm(np.diff(clip, axis=0), axis=-1).max()


def test_removing_an_order_applies_the_later_ones_again(clip):
    performance = Performance(clip, FRAME_TIME, BODY)
    a = performance.add(TimedOrder("a", "right_arm", 2.0, 0.3, 1.2))
    b = performance.add(TimedOrder("b", "right_arm", 3.0, 0.9, 1.0))
    assert performance.remove(0) == a
    alone = exaggerate(clip, FRAME_TIME, BODY, ExaggerationOrder("right_arm", 3.0, 0.9, 1.0)).positions
    np.testing.assert_allclose(performance.positions, alone)
    assert performance.orders == [b]
    performance.remove(0)
    np.testing.assert_array_equal(performance.positions, clip)
    with pytest.raises(IndexError, match="no order 0"):
        performance.remove(0)


def test_a_late_order_is_cut_at_the_clip_end(clip):
    end = (clip.shape[0] - 1) * FRAME_TIME
    fitted = fit_to_clip(TimedOrder("a", "right_arm", 2.0, end - 0.5, 1.0), clip.shape[0], FRAME_TIME)
    assert fitted.duration == pytest.approx(0.5)
    with pytest.raises(ValueError, match=f"fewer than {MIN_WINDOW_FRAMES} frames"):
        fit_to_clip(TimedOrder("a", "right_arm", 2.0, end - FRAME_TIME, 1.0), clip.shape[0], FRAME_TIME)
    with pytest.raises(ValueError, match="outside the clip"):
        fit_to_clip(TimedOrder("a", "right_arm", 2.0, end + 1, 1.0), clip.shape[0], FRAME_TIME)


def test_method_change_and_combined_result(clip):
    performance = Performance(clip, FRAME_TIME, BODY, method="smooth")
    performance.add(TimedOrder("a", "right_arm", 2.0, 0.3, 1.0))
    performance.add(TimedOrder("b", "left_arm", 2.5, 1.2, 0.8))
    smooth = performance.positions.copy()
    performance.set_method("paper")
    assert not np.allclose(smooth, performance.positions)
    combined = performance.result()
    np.testing.assert_array_equal(combined.original, clip)
    np.testing.assert_array_equal(combined.positions, performance.positions)
    assert combined.fade.shape == (clip.shape[0],) and combined.fade.max() <= 1.0
    np.testing.assert_allclose(combined.fade, np.maximum(*[r.fade for r in performance.results]))
    assert combined.window == (performance.results[0].window[0], performance.results[1].window[1])
    assert combine_results(clip, []) is None
    with pytest.raises(ValueError, match="unknown method"):
        Performance(clip, FRAME_TIME, BODY, method="wobble")
