"""The tutorials' still pictures: frame strips and curves side by side (matplotlib, no browser)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.ui.figures import curves_side_by_side, frame_strip, picture, project, strip_frames

PARENTS = [-1, 0, 1, 0]  # a root, a two-bone arm and one leg


def _motion(n=20, reach=1.0):
    t = np.linspace(0, 1, n)
    positions = np.zeros((n, 4, 3))
    positions[:, 1] = [0.0, 1.0, 0.0]
    positions[:, 2, 0] = reach * np.sin(np.pi * t)
    positions[:, 2, 1] = 1.0
    positions[:, 2, 2] = 0.3 * t  # along the line of sight of a front camera
    positions[:, 3] = [0.0, -1.0, 0.0]
    return positions


def test_strip_frames_spread_over_the_window_and_stay_in_the_clip():
    assert list(strip_frames((10, 20), 100, 6)) == [10, 12, 14, 15, 17, 19]
    frames = strip_frames((0, 5), 6, 4, lead=3)  # the lead is cut at the clip's ends
    assert frames[0] == 0 and frames[-1] == 5
    with pytest.raises(ValueError, match="no frames"):
        strip_frames((5, 5), 10, 3)


def test_projection_looks_along_the_direction():
    points = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_allclose(project(points, (0, 0, -1)), [[1.0, 2.0]])   # from the front
    np.testing.assert_allclose(project(points, (1, 0, 0)), [[3.0, 2.0]])    # from the left side
    assert np.isfinite(project(points, (0, -1, 0))).all()                   # from above


def test_a_frame_strip_draws_every_motion_at_every_frame_at_one_scale():
    original, exaggerated = _motion(), _motion(reach=2.0)
    frames = [0, 5, 10, 15]
    figure = frame_strip({"original": (original, "#E69F00"), "exaggerated": (exaggerated, "#0072B2")},
                         PARENTS, 0.1, frames, ghost=original, trail=2, floor=False, title="test")
    axes = figure.axes
    assert len(axes) == 2 * len(frames)
    bones = sum(parent >= 0 for parent in PARENTS)
    poses = lambda ax: [len(c.get_segments()) for c in ax.collections]  # noqa: E731
    assert poses(axes[0]) == [bones] and len(axes[0].lines) == 1     # the original, and the trail
    assert poses(axes[len(frames)]) == [bones, bones]                # the exaggerated over its ghost
    # seen from the front, a bone runs from its parent's (x, y) to its joint's
    np.testing.assert_allclose(axes[1].collections[0].get_segments()[0], original[frames[1]][[0, 1], :2])
    # the ghost (drawn first, underneath) is the original's pose at that frame
    ghost = axes[len(frames)].collections[0].get_segments()
    np.testing.assert_allclose(ghost, axes[0].collections[0].get_segments())
    assert {ax.get_xlim() for ax in axes} == {axes[0].get_xlim()}
    assert [ax.get_title() for ax in axes[:len(frames)]] == ["0.00 s", "0.50 s", "1.00 s", "1.50 s"]
    # The widest reach is inside every cell.
    low, high = axes[0].get_xlim()
    assert low < 0 and high > 2.0
    # With the floor: one more line, at y = 0 seen from the front; none seen from above.
    with_floor = frame_strip({"original": (original, "#E69F00")}, PARENTS, 0.1, frames)
    assert len(with_floor.axes[0].lines) == 1 and poses(with_floor.axes[0]) == [bones]
    assert with_floor.axes[0].lines[0].get_ydata()[0] == 0.0
    from_above = frame_strip({"original": (original, "#E69F00")}, PARENTS, 0.1, frames, direction=(0, -1, 0))
    assert len(from_above.axes[0].lines) == 0 and poses(from_above.axes[0]) == [bones]


def test_curves_side_by_side_and_the_picture():
    t = np.linspace(0, 2, 50)
    figure = curves_side_by_side(t, [{"title": "a", "ylabel": "F", "lines": [("x", np.sin(t), "#0072B2")]},
                                     {"title": "b", "ylabel": "m/s", "lines": [("y", t, "#D55E00"),
                                                                              ("z", -t, "#009E73")]}],
                                 window=(0.5, 1.0))
    assert [ax.get_title() for ax in figure.axes] == ["a", "b"]
    assert len(figure.axes[1].lines) == 2 and figure.axes[1].get_legend() is not None
    image = picture(figure)
    assert image.data[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="shape"):
        curves_side_by_side(t, [{"lines": [("bad", t[:3], "#000000")]}])
