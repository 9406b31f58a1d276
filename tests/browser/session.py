"""Moving around the workbench app of notebook 00 in the browser.

Steps are opened by clicking their buttons, as a user does. Only what a user
cannot do precisely enough is done through the kernel: freezing an animation
at a given time, so that two screenshots can be compared.
"""

from __future__ import annotations

from . import lab
from .server import ARTIFACTS

NOTEBOOK = "00_workbench.ipynb"

# Step button texts (workbench.ui.app.step_label: the first word of each panel's title).
MESH_STEP = "Deform"
EXAGGERATE_STEP = "Exaggerate"
RECORD_STEP = "Record"
TRAIN_STEP = "Train"
RECOGNIZE_STEP = "Recognize"
CAMERA_STEP = "Ground"


def step_buttons(page):
    """The app's step buttons (the first row of buttons under its title)."""
    return page.locator(".jp-OutputArea-output .widget-hbox").filter(
        has=page.get_by_role("button", name=RECORD_STEP, exact=True)).first.get_by_role("button")


def open_step(page, title: str, settle_ms: int = 800) -> None:
    """Click the step button ``title`` and let its views draw."""
    button = step_buttons(page).filter(has_text=title).first
    assert button.is_enabled(), f"step {title!r} is locked"
    button.click()
    # The kernel switches the step (and may compute what it shows): wait for
    # the step's own heading, then for the kernel to finish.
    heading = page.locator(".jp-OutputArea-output h3:visible", has_text=title).first
    try:
        heading.wait_for(timeout=30_000)
    except Exception as error:  # Playwright's TimeoutError: say what the page showed instead
        raise AssertionError(f"step {title!r}: its heading did not show in 30 s\n{_what_the_app_shows(page)}") from error
    lab.wait_kernel_idle(page, 60)
    page.wait_for_timeout(settle_ms)


_APP_STATE_JS = """() => {
    const headings = [...document.querySelectorAll('.jp-OutputArea-output h3')].map((h) => {
        const box = h.getBoundingClientRect();
        return `${JSON.stringify(h.textContent)} ${Math.round(box.width)}x${Math.round(box.height)}`
               + ` at y=${Math.round(box.top)} checkVisibility=${h.checkVisibility()}`;
    });
    const stacks = [...document.querySelectorAll('.jp-OutputArea-output .widget-stack')].length;
    const panel = window.jupyterapp && window.jupyterapp.shell.currentWidget;
    const kernel = panel && panel.sessionContext && panel.sessionContext.session
                   && panel.sessionContext.session.kernel;
    return `h3 in outputs: ${headings.length ? headings.join('; ') : 'none'}\n`
         + `stacks: ${stacks}; kernel: ${kernel ? kernel.status : 'none'}\n`
         + `outputs' text: ${[...document.querySelectorAll('.jp-OutputArea-output')]
                               .map((o) => o.innerText.slice(0, 300)).join(' | ')}`;
}"""


def _what_the_app_shows(page) -> str:
    """What the page holds where a step's heading was awaited (for the failure's message)."""
    try:
        seen = page.evaluate(_APP_STATE_JS)
        page.screenshot(path=str(ARTIFACTS / "step-heading-missing.png"))
    except Exception as error:  # the page itself may be gone
        return f"(the page could not be read: {error})"
    return seen + f"\nconsole errors: {page.console_log.errors()}; screenshot: {ARTIFACTS / 'step-heading-missing.png'}"


def app_output(page):
    """The output area holding the app (its title, step buttons and the open step)."""
    return page.locator(".jp-OutputArea-output").filter(
        has=page.get_by_role("button", name=RECORD_STEP, exact=True)).first


def save_app_screenshot(page, path) -> None:
    """A screenshot of the app alone (not the whole JupyterLab page)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    output = app_output(page)
    output.scroll_into_view_if_needed()
    output.screenshot(path=str(path), animations="allow")


def visible_view_indices(page) -> list[int]:
    views = lab.threejs_views(page)
    return [index for index in range(views.count()) if views.nth(index).is_visible()]


def open_mesh_step(page):
    """Open the Mesh step; return (index of the deformed view, handle of the F slider)."""
    open_step(page, MESH_STEP)
    visible = visible_view_indices(page)
    assert visible, "the Mesh step shows no 3D view"
    return visible[0], lab.slider(page, "F")


# Freeze the deformed character at one time of its clip, so its pixels depend
# only on the mesh, not on when the screenshot is taken. A time scale of 0 keeps
# the action running without advancing: pythreejs's play() always unpauses,
# and a paused action would not apply the new time to the pose.
_FREEZE = """
_mesh = app.panel("mesh")
_time = {time!r}
if _time is None:  # where the exaggeration (and so the swelling) is strongest: "Go to the peak"
    _mesh.go_to_peak()
else:
    _mesh.playhead.pause()
    _mesh.playhead.seek(_time)
print(round(app.state.expansion, 2))
"""


def pause_mesh(page, time: float | None = None) -> float:
    """Pause the deformed character at ``time`` seconds (default: the frame the
    exaggeration peaks); return the expansion F the kernel holds."""
    return float(lab.kernel_eval(page, _FREEZE.format(time=time)).strip())

LIVE_STEP = "Live"

_TRAIN = """
_train = app.panel("train")
app.state.n_iterations = 5
_train.train_button.click()
_train.thread.join(180)
print(app.state.recognizer is not None)
"""


def train_quickly(page) -> None:
    """Train the recogniser (5 Baum-Welch iterations) through the Train step's button."""
    assert lab.kernel_eval(page, _TRAIN, timeout_s=200).strip() == "True"


def open_live_step(page, clip: str = "wave"):
    """Load the bundled ``clip``, open the Live step (the clip loops); return the
    model id of its AnimationAction."""
    lab.kernel_eval(page, "from workbench.ui.app import default_sample_data\n"
                          f"app.panel('exaggerate').load(default_sample_data() / 'clips' / '{clip}.bvh')")
    open_step(page, LIVE_STEP)
    return lab.kernel_eval(page, "print(app.panel('live').live.view.stage.action.model_id)").strip()
