"""The app as a class sees it, at 1280 x 800 in JupyterLab and Chromium: each
recording listed and replayed, relabelled and deleted by clicks; the page
scrolls over a 3D view and ctrl + wheel zooms it; every step's main 3D view is
at least 640 x 480 and wholly on screen when the step opens, and its plots read
from the back of the room (tests/browser/plot_layout.py)."""

from __future__ import annotations

import json

import pytest

from . import lab, session
from .plot_layout import check_geometry, page_geometry
from .server import recorded_page

pytestmark = pytest.mark.browser

WIDTH, HEIGHT = 1280, 800


@pytest.fixture(scope="module")
def class_page(lab_server, browser, artifacts):
    with recorded_page(browser, WIDTH, HEIGHT) as page:
        run = lab.run_notebook(page, lab_server, session.NOTEBOOK, artifacts)
        assert run.errors == []
        page.evaluate("() => window.jupyterapp.shell.collapseLeft()")  # a presenter's screen
        yield page


def _scroll_app_to_top(page) -> None:
    session.app_output(page).evaluate("(out) => out.scrollIntoView({block: 'start'})")
    page.wait_for_timeout(400)


def _kernel_json(page, code: str):
    return json.loads(lab.kernel_eval(page, code).strip().splitlines()[-1])


def _row(page, index: int = 0):
    """The ``index``-th row of the recordings list (newest first)."""
    return page.locator(".jp-OutputArea-output .widget-hbox:visible").filter(
        has=page.get_by_role("button", name="Relabel")).nth(index)


_FILES = """
import json
from pathlib import Path
_s = app.state
print(json.dumps({"labels": [r.label for r in _s.recordings], "paths": list(_s.saved_paths()),
                  "on_disk": sorted(p.name for p in Path(_s.recordings_dir).glob("*.csv")),
                  "status": app.panel("record").status.value,
                  "error": repr(app.panel("record").last_error)}))
"""


def test_each_recording_is_seen_replayed_relabelled_and_deleted(class_page, artifacts):
    page = class_page
    session.open_step(page, session.RECORD_STEP)
    source = page.locator(".widget-dropdown:visible", has=page.locator(".widget-label", has_text="source"))
    source.locator("select").select_option(label="Simulated remote")
    before = len(_kernel_json(page, _FILES)["labels"])
    for expected in (before + 1, before + 2):
        page.locator(".jp-OutputArea-output button:visible", has_text="Record a simulated gesture").first.click()
        count = "print(len(app.state.recordings))"
        assert lab.wait_kernel_output(page, count, str(expected), 30) == str(expected)
        # the toggle comes back up just after the recording is kept: a click before that
        # would only lift it (seen on a busy machine), so wait as a person would
        lab.wait_kernel_output(page, "print(app.panel('record').record_button.value)", "False", 30)
    lab.wait_kernel_idle(page)
    page.wait_for_timeout(500)
    files = _kernel_json(page, _FILES)
    newest, older = files["paths"][-1].rsplit("/", 1)[-1], files["paths"][-2].rsplit("/", 1)[-1]

    # Seen: the newest first, its three axes drawn.
    row = _row(page, 0)
    assert newest in row.inner_text()
    assert row.locator("svg polyline").count() == 3
    session.save_app_screenshot(page, artifacts / "recordings-list.png")

    # Replayed: drawn in the live plot (the kernel holds its samples there).
    row.get_by_role("button", name="Replay").click()
    replayed = ("import numpy as np\n_r = app.panel('record')\n"
                "print(np.allclose(np.asarray(_r.live_lines.y), app.state.recordings[-1].accel.T))")
    assert lab.wait_kernel_output(page, replayed, "True") == "True"
    assert "Replayed" in _kernel_json(page, _FILES)["status"]

    # Relabelled: typed in the row, the file renamed, the other file untouched.
    label_box = row.locator("input").first
    label_box.fill("class wave")
    label_box.press("Tab")
    row.get_by_role("button", name="Relabel").click()
    assert lab.wait_kernel_output(page, "print(app.state.recordings[-1].label)", "class wave") == "class wave"
    files = _kernel_json(page, _FILES)
    renamed = files["paths"][-1].rsplit("/", 1)[-1]
    assert renamed.startswith("class wave-") and renamed in files["on_disk"]
    assert newest not in files["on_disk"] and older in files["on_disk"]

    # A bad label is refused where it is typed, and nothing moves.
    row = _row(page, 0)
    row.locator("input").first.fill("../escape")
    row.locator("input").first.press("Tab")
    row.get_by_role("button", name="Relabel").click()
    lab.wait_kernel_idle(page)
    assert "LabelError" in _kernel_json(page, _FILES)["error"]
    assert _kernel_json(page, _FILES)["on_disk"] == files["on_disk"]

    # Deleted: asked first; kept when the answer is no; then only that file goes.
    row = _row(page, 0)
    row.get_by_role("button", name="Delete").click()
    confirm = page.locator(".jp-OutputArea-output .widget-hbox:visible").filter(has_text="cannot be undone").first
    confirm.wait_for(state="visible")
    assert renamed in confirm.inner_text()
    confirm.get_by_role("button", name="Keep it").click()
    lab.wait_kernel_idle(page)
    assert renamed in _kernel_json(page, _FILES)["on_disk"]
    _row(page, 0).get_by_role("button", name="Delete").click()
    confirm.wait_for(state="visible")
    confirm.get_by_role("button", name="Delete").click()
    count = "print(len(app.state.recordings))"
    assert lab.wait_kernel_output(page, count, str(before + 1)) == str(before + 1)
    after = _kernel_json(page, _FILES)
    assert renamed not in after["on_disk"] and older in after["on_disk"]
    assert len(after["on_disk"]) == len(files["on_disk"]) - 1
    assert older in _row(page, 0).inner_text()
    assert lab.error_outputs(page) == []


_CAMERA = "import json\n_c = app.panel('exaggerate').view.stage.camera\nprint(json.dumps(list(_c.position)))"

_SCROLLER_JS = """(view) => {
    for (let node = view.parentElement; node; node = node.parentElement)
        if (node.scrollHeight > node.clientHeight + 4 && getComputedStyle(node).overflowY !== 'visible')
            return node.scrollTop;
    return window.scrollY;
}"""

_BROWSER_CAMERA_JS = "(id) => { const p = window.__models[id].obj.position; return [p.x, p.y, p.z]; }"


def _distance(position) -> float:
    return sum(v * v for v in position) ** 0.5


def test_the_page_scrolls_over_a_view_and_ctrl_wheel_zooms(class_page):
    page = class_page
    _scroll_app_to_top(page)
    session.open_step(page, session.EXAGGERATE_STEP)
    view = lab.threejs_views(page).nth(session.visible_view_indices(page)[0])
    camera_id = lab.kernel_eval(page, "print(app.panel('exaggerate').view.stage.camera.model_id)").strip()
    assert lab.widget_object(page, camera_id)
    box = view.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    kernel_before = _kernel_json(page, _CAMERA)
    browser_before = page.evaluate(_BROWSER_CAMERA_JS, camera_id)
    scrolled_before = view.evaluate(_SCROLLER_JS)

    page.mouse.wheel(0, 240)  # a plain wheel over the view
    page.wait_for_timeout(800)
    assert view.evaluate(_SCROLLER_JS) > scrolled_before + 100, "the page did not scroll over the view"
    assert _kernel_json(page, _CAMERA) == kernel_before
    assert page.evaluate(_BROWSER_CAMERA_JS, camera_id) == pytest.approx(browser_before, abs=1e-9)

    _scroll_app_to_top(page)
    box = view.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    scrolled = view.evaluate(_SCROLLER_JS)
    page.keyboard.down("Control")
    page.mouse.wheel(0, -200)  # ctrl + wheel away from the user: closer
    page.keyboard.up("Control")
    closer = lambda: _distance(_kernel_json(page, _CAMERA)) < 0.9 * _distance(kernel_before)
    for _ in range(50):
        if closer():
            break
        page.wait_for_timeout(100)
    assert closer(), "ctrl + wheel did not move the camera closer"
    page.wait_for_timeout(500)
    assert _distance(page.evaluate(_BROWSER_CAMERA_JS, camera_id)) < 0.9 * _distance(browser_before)
    assert abs(view.evaluate(_SCROLLER_JS) - scrolled) < 2, "ctrl + wheel scrolled the page"
    assert page.evaluate("() => window.visualViewport.scale") == 1  # and did not zoom the page
    lab.kernel_eval(page, f"app.panel('exaggerate').view.stage.camera.position = {tuple(kernel_before)!r}")


STEPS_WITH_VIEWS = (session.EXAGGERATE_STEP, session.MESH_STEP, session.CAMERA_STEP, session.LIVE_STEP)


def test_every_step_reads_from_the_back_of_the_room(class_page, artifacts):
    """Every step in turn, after training: no 3D view is blank; the main 3D view
    (where the step has one) is at least 640 x 480 and wholly on screen when the
    step opens; no plot has a legend on the data, a clipped label or small text."""
    page = class_page
    session.train_quickly(page)  # the later steps need a recogniser
    lab.wait_kernel_idle(page)
    notebook_bottom = page.evaluate(
        "() => document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-WindowedPanel-outer')"
        ".getBoundingClientRect().bottom")
    assert notebook_bottom <= HEIGHT
    buttons = session.step_buttons(page)
    titles = buttons.all_inner_texts()
    assert len(titles) == 9, titles  # eight steps of the paper's pipeline, then the live performance
    boxes, seen, problems, figures = {}, {}, [], 0
    for number, title in enumerate(titles, start=1):
        assert buttons.nth(number - 1).is_enabled(), f"step {title!r} is still locked after training"
        _scroll_app_to_top(page)
        session.open_step(page, title, settle_ms=1500)
        visible = session.visible_view_indices(page)
        seen[title] = len(visible)
        if title in STEPS_WITH_VIEWS:
            assert visible, f"step {title!r} shows no 3D view"
            box = lab.threejs_views(page).nth(visible[0]).bounding_box()
            boxes[title] = box
            page.screenshot(path=str(artifacts / f"fold-{title.lower()}.png"))
            assert box["width"] >= 640 and box["height"] >= 480, (title, box)
            assert box["x"] >= 0 and box["x"] + box["width"] <= WIDTH, (title, box)
            assert box["y"] >= 0 and box["y"] + box["height"] <= notebook_bottom, (title, box, notebook_bottom)
        blank = []
        for index in visible:  # each on screen in turn: a view draws only while it is seen
            view = lab.threejs_views(page).nth(index)
            view.scroll_into_view_if_needed()
            page.wait_for_timeout(300)
            if lab.is_blank(lab.pixels(view)):
                blank.append(index)
        assert blank == [], f"step {title!r}: 3D views {blank} are blank"
        # every figure of the step on screen in turn (the page is 800 px tall)
        for figure in session.app_output(page).locator(".bqplot:visible").all():
            figure.scroll_into_view_if_needed()
        page.wait_for_timeout(300)
        geometry = page_geometry(page)
        figures += len(geometry["figures"])
        problems += [f"step {title!r}: {problem}" for problem in check_geometry(geometry)]
        session.save_app_screenshot(page, artifacts / f"plots-step{number}.png")
    print(boxes)
    assert set(STEPS_WITH_VIEWS) <= set(boxes), boxes
    assert seen[session.MESH_STEP] >= 2, seen  # the deformed character and the undeformed one
    assert page.console_log.errors() == []
    assert figures >= 8, figures
    assert problems == []
