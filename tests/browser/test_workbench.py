"""The workbench app (notebook 00) in a real JupyterLab and headless Chromium.

One page runs the notebook once (module scope); the tests then use the app as
a person would: step buttons, the expansion slider, Play and Pause, a stroke
drawn with the mouse on the drawing pad.
"""

from __future__ import annotations

import re

import pytest

from . import lab, session
from .server import recorded_page

pytestmark = pytest.mark.browser

@pytest.fixture(scope="module")
def workbench_page(lab_server, browser, artifacts):
    """Notebook 00 run once in a page tall enough for the longest step; yields (page, NotebookRun)."""
    with recorded_page(browser, 1280, 2000) as page:
        run = lab.run_notebook(page, lab_server, session.NOTEBOOK, artifacts)
        yield page, run


def test_notebook_runs_clean(workbench_page):
    page, run = workbench_page
    assert run.errors == []
    assert run.console_errors == []
    assert run.blank_views == []


def test_expansion_slider_changes_the_mesh(workbench_page, artifacts):
    page, _ = workbench_page
    view_index, handle = session.open_mesh_step(page)
    view = lab.threejs_views(page).nth(view_index)
    before_f = session.pause_mesh(page)
    page.wait_for_timeout(400)
    before = lab.pixels(view, artifacts / "mesh-before.png")
    # Control: frozen again at the same time without touching F, nothing moves.
    session.pause_mesh(page)
    page.wait_for_timeout(400)
    control = lab.pixels(view, artifacts / "mesh-control.png")
    assert lab.changed_fraction(before, control) < 0.0005
    handle.focus()
    handle.press("End")  # F from its default to the top of the paper's range
    expected = f"{float(handle.get_attribute('aria-valuemax')):.2f}"
    assert float(expected) > before_f + 1.0
    assert lab.wait_kernel_output(page, "print(f'{app.state.expansion:.2f}')", expected) == expected
    page.wait_for_timeout(800)  # the new weight tracks arrive
    session.pause_mesh(page)
    page.wait_for_timeout(400)
    after = lab.pixels(view, artifacts / "mesh-after.png")
    lab.save_screenshot(page, artifacts, "workbench-mesh-expanded")
    assert lab.changed_fraction(before, after) > 0.001, "the mesh view did not change with F"


_BUSY_KERNEL_JS = """(seconds) => {
    const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
    kernel.requestExecute({code: `import time; time.sleep(${seconds})`, silent: true});
}"""


def test_the_page_moves_the_girth_with_f_before_the_kernel_answers(workbench_page, artifacts):
    """F is applied in the page (workbench.ui.pagegirth): with the kernel busy the
    mesh swells at once, and the kernel's own arrays, once they come, show the same."""
    page, _ = workbench_page
    view_index, handle = session.open_mesh_step(page)
    view = lab.threejs_views(page).nth(view_index)
    session.pause_mesh(page)
    handle.focus()
    handle.press("End")
    lab.wait_kernel_output(page, "print(f'{app.state.expansion:.2f}')", "3.30")
    page.wait_for_timeout(800)
    page.evaluate(_BUSY_KERNEL_JS, 4)  # the kernel sleeps: nothing it sends arrives for 4 s
    page.wait_for_timeout(300)
    # F to 1.2: the kernel's arrays could not come before its sleep ends, 3.7 s from now
    latency = lab.time_view_update(page, view_index, lambda: handle.press("Home"), timeout_ms=3000)
    assert latency is not None and latency < 2000, f"with the kernel busy the mesh followed F after {latency} ms"
    print(f"F applied in the page {latency:.0f} ms after the key press, the kernel asleep")
    in_page = lab.pixels(view, artifacts / "mesh-f-in-page.png")
    assert lab.wait_kernel_output(page, "print(f'{app.state.expansion:.2f}')", "1.20", timeout_s=30) == "1.20"
    page.wait_for_timeout(800)  # the kernel's arrays for F = 1.2 arrive and are drawn
    from_kernel = lab.pixels(view, artifacts / "mesh-f-from-kernel.png")
    assert lab.changed_fraction(in_page, from_kernel) < 0.0005, "the page's girth and the kernel's differ"
    assert page.console_log.errors() == []


def test_playing_the_animation_changes_pixels(workbench_page):
    page, _ = workbench_page
    session.open_step(page, session.EXAGGERATE_STEP)
    view_index = session.visible_view_indices(page)[0]
    view = lab.threejs_views(page).nth(view_index)
    pause = page.get_by_role("button", name="Pause").locator("visible=true").first
    play = page.get_by_role("button", name="Play").locator("visible=true").first
    pause.click()
    page.wait_for_timeout(500)
    still = lab.pixels(view)
    page.wait_for_timeout(500)
    assert lab.changed_fraction(still, lab.pixels(view)) < 0.002, "paused, yet the picture moves"
    play.click()
    page.wait_for_timeout(200)
    first = lab.pixels(view)
    # After every step was opened (views made, renderers handed between them) the page's
    # render loop had stopped here: Play must start it again (workbench.ui.pageanimation).
    assert lab.wait_for_change(page, view, first, timeout_s=3.0) > 0.002, "playing, yet the picture is still"


# Count a scene's events into window[counter] from 0: "afterRender" follows every
# frame the scene goes through; "beforeRender" fires only when it is really drawn
# (a view off the screen skips the drawing and fires "afterRender" alone).
_COUNT_EVENTS_JS = """([sceneId, event, counter]) => {
    const scene = window.__models[sceneId];
    window[counter] = 0;
    scene.__counting = scene.__counting || {};
    if (!scene.__counting[counter]) { scene.on(event, () => { window[counter]++; }); scene.__counting[counter] = true; }
}"""


def _count(page, scene_id: str, event: str, counter: str) -> None:
    page.evaluate(_COUNT_EVENTS_JS, [scene_id, event, counter])


def test_a_paused_view_draws_only_when_its_picture_changes(workbench_page):
    """Paused, the view draws nothing (a software renderer's page stays free for the
    next change); a seek or new keyframes draw it once; Play draws every frame again."""
    page, _ = workbench_page
    session.open_step(page, session.EXAGGERATE_STEP)
    scene_id = lab.kernel_eval(page, "print(app.panel('exaggerate').view.stage.scene.model_id)").strip()
    lab.widget_object(page, scene_id)
    renders = lambda: int(page.evaluate("() => window.__renders"))  # noqa: E731
    lab.kernel_eval(page, "app.panel('exaggerate').view.playhead.pause()")
    page.wait_for_timeout(800)
    _count(page, scene_id, 'afterRender', '__renders')
    page.wait_for_timeout(1500)
    assert renders() == 0, f"paused, the view drew {renders()} frames in 1.5 s"
    view = lab.threejs_views(page).nth(session.visible_view_indices(page)[0])
    before = lab.pixels(view)
    lab.kernel_eval(page, "_v = app.panel('exaggerate').view\n_v.playhead.seek(_v.playhead.duration * 0.6)")
    assert lab.wait_for_change(page, view, before, timeout_s=5.0) > 0.002, "a seek while paused drew nothing"
    drawn = renders()
    assert 1 <= drawn <= 3, f"a seek drew {drawn} frames"
    page.wait_for_timeout(1000)
    assert renders() == drawn, "after the seek the paused view went on drawing"
    lab.kernel_eval(page, "app.panel('exaggerate').view.playhead.play()")
    page.wait_for_timeout(1500)
    assert renders() - drawn >= 5, "playing again, the view does not draw every frame"
    assert page.console_log.errors() == []


_SCROLL_JS = """(top) => {
    const notebook = window.jupyterapp.shell.currentWidget.content;
    (notebook.outerNode || notebook.node).scrollTop = top;
}"""


def test_a_view_off_the_screen_skips_its_frames_and_its_animation_goes_on(workbench_page):
    """A playing view scrolled out of sight draws nothing (workbench.ui.graphics:
    DrawWhenSeen), its action still advances, and it draws again once back."""
    page, _ = workbench_page
    session.open_step(page, session.EXAGGERATE_STEP)
    scene_id, action_id = lab.kernel_eval(
        page, "_s = app.panel('exaggerate').view.stage\n"
              "app.panel('exaggerate').view.playhead.play()\n"
              "print(_s.scene.model_id, _s.action.model_id)").split()
    lab.widget_object(page, scene_id)
    lab.widget_object(page, action_id)
    view = lab.threejs_views(page).nth(session.visible_view_indices(page)[0])
    draws = lambda: int(page.evaluate("() => window.__draws"))  # noqa: E731
    _count(page, scene_id, 'beforeRender', '__draws')
    page.wait_for_timeout(1000)
    assert draws() >= 3, f"playing on the screen, the view drew {draws()} frames in 1 s"
    try:
        page.evaluate(_SCROLL_JS, 10**7)  # the end of the notebook: the app's view goes out of sight
        page.wait_for_timeout(300)
        box = view.bounding_box()
        assert box is None or box["y"] + box["height"] < 0, f"the view is still on the screen: {box}"
        _count(page, scene_id, 'beforeRender', '__draws')
        before = lab.action_time(page, action_id)
        page.wait_for_timeout(1500)
        after = lab.action_time(page, action_id)
        assert draws() == 0, f"out of sight, the view drew {draws()} frames in 1.5 s"
        assert after["running"] and after["wall"] - before["wall"] > 1000, \
            f"out of sight, the animation stopped: its clock moved {after['wall'] - before['wall']:.0f} ms"
    finally:
        page.evaluate(_SCROLL_JS, 0)
    page.wait_for_timeout(700)
    assert draws() >= 2, "back on the screen, the view does not draw"
    assert not lab.is_blank(lab.pixels(view))
    assert page.console_log.errors() == []


def test_drawing_pad_turns_a_stroke_into_a_recording(workbench_page, artifacts):
    page, _ = workbench_page
    session.open_step(page, session.RECORD_STEP)
    count = "print(len(app.state.recordings))"
    before = int(lab.kernel_eval(page, count))
    source = page.locator(".widget-dropdown:visible", has=page.locator(".widget-label", has_text="source"))
    source.locator("select").select_option(label="Drawing pad (mouse or pen)")
    # The ipycanvas pad is a bare <canvas> in the panel's row (bqplot's and
    # pythreejs's canvases sit inside their own figure/renderer elements).
    pad = page.locator(".jp-OutputArea-output .widget-hbox > canvas").first
    pad.wait_for(state="visible")
    box = pad.bounding_box()
    assert box and box["width"] > 100, box
    x0, y0 = box["x"] + 40, box["y"] + box["height"] / 2
    page.mouse.move(x0, y0)
    page.mouse.down()
    for step in range(1, 26):  # a swipe to the right, about half a second long
        page.mouse.move(x0 + step * 12, y0 - step * 2)
        page.wait_for_timeout(20)
    page.mouse.up()
    after = lab.wait_kernel_output(page, count, str(before + 1))
    lab.save_screenshot(page, artifacts, "workbench-drawing-pad")
    assert after == str(before + 1), "the stroke did not become a recording"
    saved = lab.kernel_eval(page, "_p = app.panel('record').last_path\n"
                                  "print(_p.exists(), _p.suffix, app.state.recordings[-1].n_samples > 10)")
    assert saved.split() == ["True", ".csv", "True"]
    assert page.console_log.errors() == []



def _click(page, text: str) -> None:
    """Click the visible button whose text is exactly ``text`` in the open step: the last
    such button, since the step bar above it has one-word buttons ("Train", "Recognize")."""
    exact = re.compile(rf"^\s*{re.escape(text)}\s*$")
    page.locator(".jp-OutputArea-output button:visible").filter(has_text=exact).last.click()


def test_end_to_end_record_train_recognise_exaggerate_export(workbench_page, browser, artifacts):
    """The issue's check, by clicks: record with the simulated remote, train, recognise,
    exaggerate another clip, export BVH, glTF and HTML, with no error anywhere."""
    page, _ = workbench_page
    ask = lambda code, expected, timeout_s=60.0: lab.wait_kernel_output(page, code, expected, timeout_s)

    session.open_step(page, session.RECORD_STEP)
    recordings = int(lab.kernel_eval(page, "print(len(app.state.recordings))"))
    source = page.locator(".widget-dropdown:visible", has=page.locator(".widget-label", has_text="source"))
    source.locator("select").select_option(label="Simulated remote")
    _click(page, "Record a simulated gesture")  # B only for a Wii Remote
    assert ask("print(len(app.state.recordings))", str(recordings + 1), 30) == str(recordings + 1)

    session.open_step(page, session.TRAIN_STEP)
    _click(page, "Train")
    # Wait for this training to end (a recognizer saved by an earlier test may already be loaded).
    done = ("_t = app.panel('train').thread\n"
            "print(_t is not None and not _t.is_alive() and app.state.recognizer is not None)")
    assert ask(done, "True", 120) == "True"
    lab.wait_kernel_idle(page)

    session.open_step(page, session.RECOGNIZE_STEP)
    _click(page, "Recognize")
    assert ask("print(app.state.prediction is not None)", "True") == "True"
    session.save_app_screenshot(page, artifacts / "workbench-recognised.png")

    session.open_step(page, session.EXAGGERATE_STEP)
    clip = page.locator(".widget-dropdown:visible", has=page.locator(".widget-label", has_text="clip"))
    clip.locator("select").select_option(label="kick")
    _click(page, "Load clip")
    assert ask("print(app.state.clip.source.endswith('kick.bvh'))", "True") == "True"

    session.open_step(page, session.CAMERA_STEP)
    for label in ("Export BVH", "Export glTF (.glb)", "Export HTML page"):
        _click(page, label)
        lab.wait_kernel_idle(page)
    check = ("from pathlib import Path\n"
             "print(sorted(Path(p).suffix for p in app.state.exports[-3:]))")
    assert ask(check, "['.bvh', '.glb', '.html']") == "['.bvh', '.glb', '.html']"
    session.save_app_screenshot(page, artifacts / "workbench-exported.png")
    _check_exports(page, browser, artifacts)

    failed = lab.kernel_eval(page, "print({p.key: repr(p.last_error) for p in app.panels if p.last_error})")
    assert failed.strip() == "{}"
    assert lab.error_outputs(page) == []
    errors = page.console_log.errors()
    assert errors == []


# What the exports must hold, asked of the kernel that wrote them: the BVH file,
# loaded again, puts every joint where the (grounded) result has it; the .glb
# passes the Khronos glTF validator with no error.
EXPORT_CHECK = """
import json
import numpy as np
from workbench.mesh.gltf import validate_glb
from workbench.motion.bvh import load_bvh
from workbench.motion.kinematics import forward_kinematics
paths = {p.rsplit('.', 1)[-1]: p for p in app.state.exports[-3:]}
result = app.state.result  # the final, ground-corrected result
motion = load_bvh(paths['bvh'], unit_scale=float(app.state.clip.unit_scale))
skeleton = app.state.clip.skeleton
reloaded = forward_kinematics(motion)[:, [motion.skeleton.index(n) for n in skeleton.names]]
size = float(np.ptp(result.positions, axis=(0, 1)).max())
report = validate_glb(paths['glb'])
print(json.dumps({'frames': [motion.n_frames, int(result.positions.shape[0])],
                  'frame_time': [motion.frame_time, float(result.frame_time)],
                  'bvh_error': float(np.abs(reloaded - result.positions).max()) / size,
                  'moved': float(np.abs(result.positions - result.original).max()) / size,
                  'glb_errors': report['issues']['numErrors'], 'html': paths['html']}))
"""


def _check_exports(page, browser, artifacts):
    import json

    found = json.loads(lab.kernel_eval(page, EXPORT_CHECK, timeout_s=180).strip().splitlines()[-1])
    assert found["frames"][0] == found["frames"][1]
    assert abs(found["frame_time"][0] - found["frame_time"][1]) < 1e-9
    assert found["moved"] > 1e-3, "the exported result is not exaggerated"
    assert found["bvh_error"] < 1e-6, "the BVH file does not put the joints where the result has them"
    assert found["glb_errors"] == 0
    _html_page_plays_offline(browser, found["html"], artifacts)


def _html_page_plays_offline(browser, path, artifacts):
    """The exported page, opened from disk with the network off: no request leaves the
    file, nothing fails, and its Play button moves the picture."""
    from pathlib import Path

    context = browser.new_context(viewport={"width": 1000, "height": 800}, offline=True)
    outside = []
    context.route("**/*", lambda route: (route.continue_() if route.request.url.startswith("file:")
                                         else (outside.append(route.request.url), route.abort())))
    page = context.new_page()
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    try:
        page.goto(Path(path).resolve().as_uri())
        view = page.locator(".jupyter-threejs").first
        view.wait_for(state="visible", timeout=60_000)
        page.wait_for_timeout(1500)
        play = page.locator(".widget-play button").first
        play.wait_for(state="visible", timeout=30_000)
        still = lab.pixels(view)
        page.wait_for_timeout(500)
        assert lab.changed_fraction(still, lab.pixels(view)) < 0.002, "the page moves before Play"
        play.click()
        page.wait_for_timeout(300)
        first = lab.pixels(view, save=artifacts / "exported-page-playing.png")
        moved = 0.0
        for _ in range(12):  # software WebGL may draw a frame only every second or so
            page.wait_for_timeout(500)
            now = lab.pixels(view)
            moved = max(lab.changed_fraction(first, now), lab.changed_fraction(still, now))
            if moved > 0.002:
                break
        assert moved > 0.002, "Play does not move the picture"
        assert outside == [], f"the exported page asked the network for {outside}"
        assert errors == []
    finally:
        context.close()
