"""The live performance in a real JupyterLab and Chromium: the kernel knows the
time the browser shows; a gesture performed with the simulated remote while the
wave plays exaggerates it from the time of the press; the timeline lists it; the
exported page and BVH replay it."""

from __future__ import annotations

import re

import pytest

from . import lab, session
from .server import recorded_page

pytestmark = pytest.mark.browser

FRAME_S = 1 / 30  # the bundled clips' frame time


def _circular(a: float, b: float, period: float) -> float:
    d = (a - b) % period
    return min(d, period - d)


@pytest.fixture(scope="module")
def live_page(lab_server, browser, artifacts):
    with recorded_page(browser, 1280, 2000) as page:
        run = lab.run_notebook(page, lab_server, session.NOTEBOOK, artifacts)
        assert run.errors == []
        session.train_quickly(page)
        yield page, session.open_live_step(page)


def _screen(page, artifacts, name: str) -> None:
    """What a 1280 x 800 screen shows of the Live step (side bar closed, the
    step's heading at the top), saved as ``name``.png."""
    page.set_viewport_size({"width": 1280, "height": 800})
    page.evaluate("() => window.jupyterapp.shell.collapseLeft()")
    heading = page.locator(".jp-OutputArea-output h3:visible", has_text=session.LIVE_STEP).first
    heading.evaluate("(element) => element.scrollIntoView({block: 'start'})")
    page.wait_for_timeout(1500)
    lab.save_screenshot(page, artifacts, name)
    page.evaluate("() => window.jupyterapp.shell.expandLeft()")
    page.set_viewport_size({"width": 1280, "height": 2000})


def _kernel_time(page, wall_ms: float) -> float:
    return float(lab.kernel_eval(page, f"print(app.panel('live').live.playhead.time_at_wall({wall_ms / 1000!r}))"))


def test_the_kernel_knows_the_time_the_browser_shows(live_page, artifacts):
    page, action_id = live_page
    assert lab.widget_object(page, action_id)
    duration = float(lab.kernel_eval(page, "print(app.panel('live').live.playhead.duration)"))
    errors = []
    for _ in range(8):
        shown = lab.action_time(page, action_id)
        assert shown["running"] and shown["timeScale"] == 1.0  # the clip loops
        errors.append(_circular(_kernel_time(page, shown["wall"]), shown["time"], duration))
        page.wait_for_timeout(300)
    assert max(errors) < FRAME_S, f"kernel and browser disagree by {max(errors) * 1000:.0f} ms"
    # and now: the time the kernel would start a new action at (or move the slider to)
    page.evaluate(_SAMPLE_JS, action_id)
    page.wait_for_timeout(200)
    wall, now = (float(v) for v in lab.kernel_eval(
        page, "import time as _t\n_h = app.panel('live').live.playhead\nprint(_t.time(), _h.time())").split())
    page.wait_for_timeout(200)
    shown = _shown_at(page, wall)
    assert _circular(now, shown, duration) < FRAME_S, \
        f"the kernel's present time is {now:.3f} s, the page showed {shown:.3f} s"
    _screen(page, artifacts, "live-before-1280x800")


_SAMPLE_JS = """(modelId) => {
    const model = window.__models[modelId];
    window.__samples = [];
    window.__sampler = setInterval(() => window.__samples.push(
        {time: model.obj.time, wall: performance.timeOrigin + model.timer.oldTime}), 15);
}"""


def _shown_at(page, wall_s: float) -> float:
    """What the sampled action showed at ``wall_s`` (time.time() seconds): the
    sample of the last frame drawn before it, advanced at the wall clock's rate."""
    samples = page.evaluate("() => { clearInterval(window.__sampler); return window.__samples; }")
    before = [s for s in samples if s["wall"] <= wall_s * 1000] or samples[:1]
    last = max(before, key=lambda s: s["wall"])
    return last["time"] + (wall_s * 1000 - last["wall"]) / 1000


def test_a_gesture_exaggerates_from_the_press(live_page, artifacts):
    page, action_id = live_page
    assert lab.widget_object(page, action_id)
    duration = float(lab.kernel_eval(page, "print(app.panel('live').live.playhead.duration)"))
    page.evaluate(_SAMPLE_JS, action_id)  # what the browser shows while the gesture is performed
    count = "print(len(app.panel('live').live.orders))"
    # The simulated remote's performances vary (tempo, size, tilt): one may be answered
    # "unknown" and order nothing; the press timing is what is checked, on the first accepted.
    releases = "print(len(app.panel('live').live.releases))"
    # a gesture on a limb that moves in the wave (the right arm), so the order shows
    gesture = page.locator(".widget-dropdown:visible",
                           has=page.locator(".widget-label", has_text=re.compile(r"^\s*gesture\s*$")))
    gesture.locator("select").select_option("swipe_right")
    lab.wait_kernel_output(page, "print(app.panel('live').live.gesture.value)", "swipe_right")
    for attempt in range(1, 5):
        page.locator(".jp-OutputArea-output button:visible", has_text="Perform (press B)").first.click()
        lab.wait_kernel_output(page, releases, str(attempt), timeout_s=30)
        if lab.kernel_eval(page, count).strip() == "1":
            break
    assert lab.kernel_eval(page, count).strip() == "1", \
        lab.kernel_eval(page, "print([r.message for r in app.panel('live').live.releases])")
    press_wall, start = (float(v) for v in lab.kernel_eval(
        page, "_l = app.panel('live').live\nprint(_l.press_wall, _l.orders[0].start)").split())
    moved = lab.kernel_eval(page, "from workbench.ui.live import STILL_FRACTION, figure_height\n"
                                  "_l = app.panel('live').live\n"
                                  "print(_l.orders[0].group, _l.releases[-1].change / figure_height(_l.performance.original),"
                                  " STILL_FRACTION)").split()
    assert float(moved[1]) >= float(moved[2]), f"the order on the {moved[0]} changes nothing visible: {moved}"
    shown_at_press = _shown_at(page, press_wall)
    difference = _circular(start, shown_at_press, duration)
    print(f"order starts at {start:.3f} s; the browser showed {shown_at_press:.3f} s at the press "
          f"(difference {difference * 1000:.0f} ms)")
    assert difference < FRAME_S, f"the order starts {difference * 1000:.0f} ms away from the press"
    # the order is on the timeline, and the new motion plays on without a restart
    rows = page.locator(".jp-OutputArea-output .widget-html:visible", has_text=f"at {start:.2f} s \u2192")
    assert rows.count() == 1, "the timeline does not list the order at its start"
    # the same action plays on, sampling the exaggerated keyframes sent in place
    same_id = lab.kernel_eval(page, "print(app.panel('live').live.view.stage.action.model_id)").strip()
    assert same_id == action_id
    page.wait_for_timeout(500)
    assert lab.action_time(page, action_id)["running"]
    expected = lab.kernel_eval(page, "_t = app.panel('live').live.view.tracks\n"
                                     "print(max(range(len(_t)), key=lambda i: float(abs(_t[i]['values'] - "
                                     "_t[i + len(_t) // 2]['values']).max()) if i < len(_t) // 2 else -1))")
    index = int(expected)  # the result's track that moved most from its ghost's
    values = lab.kernel_eval(page, f"print(*app.panel('live').live.view.tracks[{index}]['values'][:12])")
    sampled = page.evaluate("([a, i]) => Array.from(window.__models[a].obj._interpolants[i].sampleValues"
                            ".slice(0, 12))", [action_id, index])
    assert sampled == pytest.approx([float(v) for v in values.split()], abs=1e-5)
    lab.save_screenshot(page, artifacts, "workbench-live")
    session.save_app_screenshot(page, artifacts / "workbench-live-step.png")
    _screen(page, artifacts, "live-after-1280x800")
    assert page.console_log.errors() == []


def test_the_export_replays_the_performance(live_page, browser, artifacts):
    page, _ = live_page
    count = "print(len(app.panel('live').live.orders))"
    if int(lab.kernel_eval(page, count)) == 0:
        # Run alone (or after a press test whose performances were all answered "unknown"):
        # the export is checked on an order given directly, as a notebook can.
        lab.kernel_eval(page, "from workbench.pipeline.orders import TimedOrder\n"
                              "app.panel('live').live.add_order(TimedOrder('push', 'right_arm', 2.5, 0.5, 1.0))")
    assert int(lab.kernel_eval(page, count)) >= 1
    for label in ("Export BVH", "Export HTML page"):
        page.locator(".jp-OutputArea-output button:visible", has_text=label).first.click()
        lab.wait_kernel_idle(page)
    check = ("import numpy as np\nfrom pathlib import Path\nfrom workbench.motion.bvh import load_bvh\n"
             "from workbench.motion.kinematics import forward_kinematics\n"
             "_l = app.panel('live').live\n_p = [Path(p) for p in app.state.exports[-2:]]\n"
             "_m = load_bvh(_p[0]); _names = list(_m.skeleton.names)\n"
             "_i = [_names.index(n) for n in _l.motion.skeleton.names]\n"
             "print(float(np.abs(forward_kinematics(_m)[:, _i] - _l.positions).max()) < 1e-3, _p[1])")
    replays, html = lab.kernel_eval(page, check).split()
    assert replays == "True"  # the BVH holds the whole performance
    with recorded_page(browser, 1280, 800) as exported:
        exported.goto(f"file://{html}")
        view = exported.locator(".jupyter-threejs").first
        view.wait_for(state="visible", timeout=30_000)
        exported.wait_for_timeout(1500)
        still = lab.pixels(view, artifacts / "live-export.png")
        assert not lab.is_blank(still)
        # the page's own play button (no kernel) plays the performance
        exported.locator("button").first.click()
        # (software WebGL, the exported page multisampled, the lab's page open beside it: a
        # frame can take a while on a busy machine, hence the 8 s)
        assert lab.wait_for_change(exported, view, still, timeout_s=8.0) > 0.002, \
            "the exported page's play button does not play the performance"
