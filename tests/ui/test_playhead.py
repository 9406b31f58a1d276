"""The playhead: clip-time arithmetic, views and cursors following it (no browser)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.ui import plots
from workbench.ui.playhead import Playhead
from workbench.ui.view3d import SkeletonView


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def _view(playhead=None):
    rng = np.random.default_rng(1)
    view = SkeletonView(160, 120)
    if playhead is not None:
        view.use_playhead(playhead)
    view.show(np.cumsum(rng.normal(scale=0.1, size=(61, 3, 3)), axis=0), 1 / 30, [-1, 0, 1])
    return view


def test_time_is_clip_time_arithmetic_and_loops():
    clock = Clock()
    playhead = Playhead(2.0, clock=clock, tick_s=None)
    playhead.seek(0.5)
    clock.now += 1.0
    assert playhead.time() == 0.5  # held
    playhead.play()
    clock.now += 1.2
    assert playhead.time() == pytest.approx(1.7)
    clock.now += 0.5
    assert playhead.time() == pytest.approx(0.2)  # looped over the 2 s clip
    assert playhead.pause() == pytest.approx(0.2)
    clock.now += 3
    assert playhead.time() == pytest.approx(0.2)
    assert playhead.seek(9.0) == 2.0  # clamped


def test_views_and_cursors_follow_and_a_new_clip_keeps_the_time():
    clock = Clock()
    playhead = Playhead(clock=clock, tick_s=None)
    one, two = _view(playhead), _view(playhead)
    figure, lines = plots.line_plot("F", "t", "F", ["x"])
    cursor = playhead.add_cursor(figure)
    assert cursor in figure.marks and cursor.scales["x"] is lines.scales["x"]
    playhead.seek(1.25)
    for view in (one, two):
        assert view.stage.action.time == pytest.approx(1.25) and view.stage.action.timeScale == 0.0
    np.testing.assert_allclose(cursor.x, [1.25, 1.25])
    assert playhead.scrub.value == pytest.approx(1.25)
    playhead.play()
    clock.now += 0.5
    playhead.tick()  # what the ticker does while playing: slider and cursors follow
    assert playhead.scrub.value == pytest.approx(1.75) and cursor.x[0] == pytest.approx(1.75)
    assert one.stage.action.time == pytest.approx(1.25)  # the browser advances it, not the kernel
    # a parameter change makes a new action: it starts where the playhead is, playing
    old = one.stage.action
    rng = np.random.default_rng(2)
    one.show(np.cumsum(rng.normal(scale=0.1, size=(61, 3, 3)), axis=0), 1 / 30, [-1, 0, 1])
    assert one.stage.action is not old
    assert one.stage.action.time == pytest.approx(1.75) and one.stage.action.timeScale == 1.0
    # the slider, dragged by the user, moves every view
    playhead.pause()
    playhead.scrub.value = 0.4
    assert one.stage.action.time == pytest.approx(0.4) and two.stage.action.time == pytest.approx(0.4)


def test_unchanged_tracks_are_not_sent_again():
    view = _view()
    first = {t.name: t for t in view.stage.action.clip.tracks}
    rng = np.random.default_rng(1)
    clip = np.cumsum(rng.normal(scale=0.1, size=(61, 3, 3)), axis=0)
    clip[:, 2] += 0.5  # only the last point moves
    view.show(clip, 1 / 30, [-1, 0, 1])
    second = {t.name: t for t in view.stage.action.clip.tracks}
    same = sorted(name for name in first if first[name] is second[name])
    new = sorted(name for name in first if first[name] is not second[name])
    # the moved point's sphere and the bone ending there (whose length and turn changed)
    assert new == ["xb2.quaternion", "xb2.scale", "xj2.position"]
    assert "xj0.position" in same and "xb1.position" in same
