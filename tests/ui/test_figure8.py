"""Figure 8's outlines: each segment's silhouette from its projected vertices."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.ui.figure8 import segment_outlines


def _polygon_area(x, y):
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_each_segment_is_outlined_by_its_hull_and_rows_are_closed():
    rng = np.random.default_rng(3)
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
    inside = rng.uniform([0.1, 0.1], [1.9, 0.9], size=(26, 2))
    triangle = np.array([[5.0, 5.0], [7.0, 5.0], [6.0, 8.0]])
    within = triangle.mean(axis=0) + (rng.uniform(-0.2, 0.2, size=(27, 2)))
    points = np.concatenate([square, inside, triangle, within])
    x, y = segment_outlines(points, 30)
    assert x.shape == y.shape == (2, 5)  # the square's 4 corners and the first again
    corners = {tuple(p) for p in zip(x[0], y[0])}
    assert corners == {tuple(p) for p in square}
    assert {tuple(p) for p in zip(x[1], y[1])} == {tuple(p) for p in triangle}
    # padding repeats the first point, so the polygon's area is the hull's
    assert _polygon_area(x[0], y[0]) == pytest.approx(2.0)
    assert _polygon_area(x[1], y[1]) == pytest.approx(3.0)
    np.testing.assert_array_equal(x[:, -1], x[:, 0])
    np.testing.assert_array_equal(y[:, -1], y[:, 0])


def test_a_flat_segment_is_drawn_as_its_two_ends():
    line = np.stack([np.linspace(0.0, 1.0, 6), np.linspace(0.0, 2.0, 6)], axis=1)
    x, y = segment_outlines(line, 6)
    assert sorted(zip(x[0], y[0]))[0] == (0.0, 0.0) and sorted(zip(x[0], y[0]))[-1] == (1.0, 2.0)


def test_points_that_do_not_split_into_segments_are_refused():
    with pytest.raises(ValueError, match=r"expected \(S \* 4, 2\) points"):
        segment_outlines(np.zeros((6, 2)), 4)
