"""Round tick values on the line plots (bqplot's num_ticks spreads them from the
data's minimum to its maximum: 0.00632, -0.0171, ...)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.ui import plots


@pytest.mark.parametrize("low, high, count, expected", [
    (-0.0171, 4.38, 6, [0, 1, 2, 3, 4]),
    (-0.018, 0.0306, 5, [-0.01, 0, 0.01, 0.02, 0.03]),
    (0, 1, 5, [0, 0.25, 0.5, 0.75, 1]),
    (0, 110, 6, [0, 20, 40, 60, 80, 100]),
    (-812.3, -700.1, 5, [-800, -780, -760, -740, -720]),
    (0.5, 0.5, 5, [0.5]),
])
def test_ticks_are_round_and_within_the_range(low, high, count, expected):
    ticks = plots.nice_ticks(low, high, count)
    np.testing.assert_allclose(ticks, expected, atol=1e-12)
    assert len(ticks) <= count and (ticks >= low).all() and (ticks <= high).all()


def test_no_ticks_without_a_range():
    assert plots.nice_ticks(np.nan, 1.0).size == 0


def test_a_line_plot_gets_round_ticks_with_its_data():
    figure, lines = plots.line_plot("Lowest point", "time (s)", "height (m)", ["before", "after"])
    t = np.linspace(-0.0171, 4.38, 50)
    plots.set_lines(lines, t, [np.linspace(0.0, 1.0, 50), np.linspace(0.2, 0.9, 50)])
    x_axis, y_axis = figure.axes[:2]
    np.testing.assert_allclose(x_axis.tick_values, [0, 1, 2, 3, 4])
    np.testing.assert_allclose(y_axis.tick_values, [0, 0.25, 0.5, 0.75, 1])


def test_a_fixed_range_sets_the_ticks():
    figure, lines = plots.line_plot("F", "time (s)", "F", ["F"], y_range=(-1.0, 3.0))
    plots.set_lines(lines, [0.0, 1.0], [[1.0, 2.0]])
    np.testing.assert_allclose(figure.axes[1].tick_values, [-1, 0, 1, 2, 3])


def test_the_features_scatter_gets_round_ticks():
    """The Resample step's scatter of every frame (PC1 against PC2): round values on
    both axes, within the points' range (bqplot alone printed -3.1 and -2.41 side by side)."""
    figure, scatter = plots.scatter_plot("Every frame, by gesture", "PC1", "PC2")
    scatter.x = np.array([-3.1, -2.41, 0.3, 2.97])
    scatter.y = np.array([-0.83, 0.12, 1.9, 0.5])
    plots.round_ticks(figure, scatter)
    x_axis, y_axis = figure.axes[:2]
    np.testing.assert_allclose(x_axis.tick_values, [-3, -2, -1, 0, 1, 2])
    np.testing.assert_allclose(y_axis.tick_values, [-0.5, 0, 0.5, 1, 1.5])
