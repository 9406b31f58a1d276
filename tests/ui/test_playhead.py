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
    # a parameter change keeps the action (its tracks take the new keyframes): it plays on
    old = one.stage.action
    one.stage.page_animation().running = True  # as the page says once its script runs
    rng = np.random.default_rng(2)
    one.show(np.cumsum(rng.normal(scale=0.1, size=(61, 3, 3)), axis=0), 1 / 30, [-1, 0, 1])
    assert one.stage.action is old and old.timeScale == 1.0
    # a clip of another length makes a new action: it starts where the playhead is, playing
    one.show(np.cumsum(rng.normal(scale=0.1, size=(91, 3, 3)), axis=0), 1 / 30, [-1, 0, 1])
    assert one.stage.action is not old
    assert one.stage.action.time == pytest.approx(1.75) and one.stage.action.timeScale == 1.0
    # the slider, dragged by the user, moves every view
    playhead.pause()
    playhead.scrub.value = 0.4
    assert one.stage.action.time == pytest.approx(0.4) and two.stage.action.time == pytest.approx(0.4)


def test_only_changed_keyframes_are_sent_in_place(monkeypatch):
    from ipywidgets import Widget

    view = _view()
    action = view.stage.action
    view.stage.page_animation().running = True  # as the page says once its script runs
    first = {t.name: (t, np.array(t.values)) for t in action.clip.tracks}
    rng = np.random.default_rng(1)
    clip = np.cumsum(rng.normal(scale=0.1, size=(61, 3, 3)), axis=0)
    clip[:, 2] += 0.5  # only the last point moves
    sent, messages = [], []
    monkeypatch.setattr(Widget, "send_state", lambda self, key=None: sent.append(
        (self, [key] if isinstance(key, str) else sorted(key or ()))))
    monkeypatch.setattr(Widget, "send", lambda self, content, buffers=None: messages.append(
        (self, content, buffers)))
    view.show(clip, 1 / 30, [-1, 0, 1])
    assert view.stage.action is action  # no new clip or action: the page plays on
    second = {t.name: t for t in action.clip.tracks}
    assert all(first[name][0] is second[name] for name in first)  # the same widgets
    changed = sorted(name for name in first if not np.array_equal(first[name][1], second[name].values))
    # the moved point's sphere and the bone ending there (whose length and turn changed)
    assert changed == ["xb2.quaternion", "xb2.scale", "xj2.position"]
    # no track sends anything itself: the changed ones go to the page script in one message
    widgets = [t for t, _ in first.values()]
    assert [widget.name for widget, keys in sent if keys and any(widget is t for t in widgets)] == []
    assert len(messages) == 1
    script, content, buffers = messages[0]
    assert script is view.stage.page_animation() and content["kind"] == "keyframes"
    by_id = {f"IPY_MODEL_{t.model_id}": t for t in widgets}
    assert sorted(by_id[ref].name for ref in content["tracks"]) == changed
    data = np.frombuffer(buffers[0], dtype=np.float32)
    assert sum(content["lengths"]) == data.size
    offsets = np.concatenate([[0], np.cumsum(content["lengths"])])
    for k, ref in enumerate(content["tracks"]):  # each slice is that track's new values
        np.testing.assert_array_equal(data[offsets[k]:offsets[k + 1]], by_id[ref].values)


def test_keyframes_go_in_a_new_action_until_the_page_script_runs():
    view = _view()
    action = view.stage.action
    rng = np.random.default_rng(4)
    view.show(np.cumsum(rng.normal(scale=0.1, size=(61, 3, 3)), axis=0), 1 / 30, [-1, 0, 1])
    assert view.stage.action is not action  # no page script running yet: a new clip and action
    assert view.stage.page_animation() is not None and not view.stage.page_animation().running


def _report(playhead, time, wall, scale=1.0, epoch=None):
    """A report as the page's script sends it (wall in milliseconds)."""
    browser = playhead.browser
    content = {"action": playhead.followed_action().model_id, "time": time, "wall": wall * 1000.0,
               "scale": scale, "duration": playhead.duration,
               "epoch": browser.epoch if epoch is None else epoch}
    browser._on_report(browser, content, [])


def test_the_page_reports_what_it_shows_and_the_kernel_follows_it():
    import time

    playhead = Playhead(tick_s=None)  # the real clock: reports are in wall-clock time
    view = _view(playhead)
    duration = playhead.duration
    assert duration == pytest.approx(2.0)
    playhead.play()
    browser = playhead.browser
    assert browser.action is view.stage.action and browser.epoch >= 1
    now = time.time()
    # the page applied the play late and a frame later: it shows 0.4 s behind the kernel's arithmetic
    kernel_guess = playhead.time()
    _report(playhead, 0.1, now - 0.5)
    assert playhead.time() == pytest.approx(0.6, abs=0.02)
    assert abs(playhead.time() - kernel_guess) > 0.3
    assert playhead.time_at_wall(now - 0.2) == pytest.approx(0.4, abs=1e-6)
    # it loops at the clip's duration
    assert playhead.time_at_wall(now - 0.5 + duration + 0.25) == pytest.approx(0.35, abs=1e-6)
    # a report sent before the page applied the kernel's latest move is history, not the present
    playhead.seek(1.5)
    _report(playhead, 0.7, now + 0.1, epoch=browser.epoch - 1)
    assert playhead.time() == pytest.approx(1.5, abs=0.05)  # the kernel's own move, not yet confirmed
    assert playhead.time_at_wall(now + 0.2) == pytest.approx(0.8, abs=1e-6)  # what the page showed then
    _report(playhead, 1.5, now + 0.3)
    assert playhead.time_at_wall(now + 0.5) == pytest.approx(1.7, abs=1e-6)
    # a report of another action (the one before a new clip) does not count for the new one
    old = view.stage.action
    view.show(np.cumsum(np.random.default_rng(3).normal(scale=0.1, size=(91, 3, 3)), axis=0), 1 / 30,
              [-1, 0, 1])
    assert browser.action is view.stage.action is not old
    browser._on_report(browser, {"action": old.model_id, "epoch": browser.epoch, "time": 0.0,
                                 "wall": time.time() * 1000, "scale": 1.0, "duration": duration}, [])
    assert browser.current() is None
    # held: the page's held time
    playhead.pause()
    _report(playhead, 0.9, time.time(), scale=0.0)
    assert playhead.time() == pytest.approx(0.9)
    # what is not a report is ignored
    browser._on_report(browser, {"something": "else"}, [])
    assert playhead.time() == pytest.approx(0.9)


def test_the_slider_s_own_values_coming_back_from_the_page_do_not_seek():
    """The page sends the ticker's slider values back, rounded its own way and a
    round trip late: those must not move the views back; a user's drag does."""
    clock = Clock()
    playhead = Playhead(clock=clock, tick_s=None)
    view = _view(playhead)
    playhead.play()
    clock.now += 0.22
    playhead.tick()  # the slider shows 0.22
    clock.now += 0.3
    playhead.tick()
    action_time = view.stage.action.time
    playhead.scrub.value = 0.21999999999999997  # the page's echo of 0.22, late
    assert playhead.time() == pytest.approx(0.52) and view.stage.action.time == action_time
    playhead.scrub.value = 1.4  # the user drags the slider
    assert playhead.time() == pytest.approx(1.4) and view.stage.action.time == pytest.approx(1.4)
