"""Driving JupyterLab from Playwright: open a notebook, run it, read what it shows.

Everything goes through JupyterLab's own application object, which the test
server exposes as ``window.jupyterapp`` (``--LabApp.expose_app_in_browser``).
Pixel checks work on screenshots decoded by :mod:`pngdecode`; the latency
measurement reads the canvas inside the page (pythreejs renderers are created
with ``preserveDrawingBuffer``, so their pixels can be read back).

Written here because no maintained library drives JupyterLab notebooks from
Playwright in Python (galata is JupyterLab's TypeScript-only test kit).
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .pngdecode import decode_png

# The notebook panel that is open in the main area.
_PANEL = "window.jupyterapp.shell.currentWidget"
# Every promise the tests await in the page is bounded: one that never settles
# (a lost kernel reply) must fail the test that waits for it, not hang the run.
_WITHIN_JS = """const within = (promise, ms, what) => Promise.race([promise, new Promise((_, reject) =>
            setTimeout(() => reject(new Error(what + ' did not finish within ' + ms + ' ms')), ms))]);"""

# A pythreejs Renderer's view: a div holding its <canvas> (or, when the view
# gave its WebGL context back to pythreejs's pool of 8, an <img> snapshot).
THREEJS_VIEW = ".jp-OutputArea-output .jupyter-threejs"


def open_notebook(page, server, notebook: str, timeout_s: float = 60.0) -> None:
    """Open ``notebook`` in a fresh workspace and wait until its kernel is idle."""
    page.goto(server.workspace_url(notebook), wait_until="domcontentloaded", timeout=timeout_s * 1000)
    page.wait_for_function(
        f"""() => {{
            const panel = window.jupyterapp && {_PANEL};
            return !!(panel && panel.sessionContext && panel.context &&
                      panel.context.path.endsWith({notebook!r}));
        }}""",
        timeout=timeout_s * 1000,
    )
    page.evaluate(f"""async (ms) => {{
        {_WITHIN_JS}
        await within({_PANEL}.sessionContext.ready, ms, 'the kernel session of the notebook');
        await within({_PANEL}.context.ready, ms, 'the file of the notebook');
    }}""", timeout_s * 1000)
    wait_kernel_idle(page, timeout_s)


def wait_kernel_idle(page, timeout_s: float = 60.0) -> None:
    page.wait_for_function(
        f"""() => {{
            const kernel = {_PANEL}.sessionContext.session && {_PANEL}.sessionContext.session.kernel;
            return !!kernel && kernel.status === 'idle';
        }}""",
        timeout=timeout_s * 1000,
    )


def run_all_cells(page, timeout_s: float = 90.0) -> float:
    """Run every cell as the menu does; return the seconds it took.

    ``notebook:run-all-cells`` resolves once the cells are queued, so this waits
    until every code cell has an execution count and the kernel is idle again.
    The clock starts before the outputs are cleared, which takes milliseconds.
    """
    start = time.monotonic()
    # Stored outputs (nbval keeps them in the files) would make the notebook
    # look finished already: clear them, so every count below is from this run.
    page.evaluate(
        f"""async (ms) => {{
            {_WITHIN_JS}
            await within(window.jupyterapp.commands.execute('notebook:clear-all-cell-outputs'), ms,
                         'clearing the outputs');
            for (const c of {_PANEL}.content.widgets) if (c.model.type === 'code') c.model.executionCount = null;
            // The command's promise ends when the cells have run; the wait below says so
            // with a time limit, so it is started and not awaited here.
            window.jupyterapp.commands.execute('notebook:run-all-cells');
        }}""",
        timeout_s * 1000,
    )
    page.wait_for_function(
        f"""() => {{
            const kernel = {_PANEL}.sessionContext.session && {_PANEL}.sessionContext.session.kernel;
            const cells = {_PANEL}.content.widgets;
            return !!kernel && kernel.status === 'idle' &&
                   cells.every(c => c.model.type !== 'code' || c.model.executionCount !== null);
        }}""",
        timeout=timeout_s * 1000,
        polling=100,
    )
    return time.monotonic() - start


def error_outputs(page) -> list[str]:
    """Every error output in the open notebook, and widgets that failed to show."""
    errors = page.evaluate(
        f"""() => {{
            const found = [];
            for (const cell of {_PANEL}.content.widgets) {{
                if (cell.model.type !== 'code') continue;
                for (const output of cell.model.outputs.toJSON()) {{
                    if (output.output_type === 'error')
                        found.push(output.ename + ': ' + output.evalue);
                }}
            }}
            return found;
        }}"""
    )
    broken = page.locator(".jp-OutputArea-output", has_text="Error displaying widget")
    errors += [f"widget failed to display: {text}" for text in broken.all_inner_texts()]
    return errors


def stderr_outputs(page) -> list[str]:
    """Text of stderr outputs (warnings) in the open notebook."""
    return page.evaluate(
        f"""() => {{
            const found = [];
            for (const cell of {_PANEL}.content.widgets) {{
                if (cell.model.type !== 'code') continue;
                for (const output of cell.model.outputs.toJSON())
                    if (output.output_type === 'stream' && output.name === 'stderr')
                        found.push(Array.isArray(output.text) ? output.text.join('') : output.text);
            }}
            return found;
        }}"""
    )


def kernel_eval(page, code: str, timeout_s: float = 120.0) -> str:
    """Run ``code`` in the open notebook's kernel (not as a cell); return its stdout.

    Lets a test ask the kernel what the front end's actions did (for example,
    how many recordings the session holds) without adding cells to the notebook.
    Raises AssertionError with the traceback when the code fails, and with what
    was seen (the output so far, the kernel's status and connection) when no
    reply comes within ``timeout_s``: a lost reply must fail the test, not hang it.
    """
    result = page.evaluate(
        f"""async ([code, timeoutMs]) => {{
            const kernel = {_PANEL}.sessionContext.session.kernel;
            const future = kernel.requestExecute({{code, silent: false, store_history: false}});
            let out = '', error = null;
            future.onIOPub = (msg) => {{
                const t = msg.header.msg_type;
                if (t === 'stream') out += msg.content.text;
                else if (t === 'error') error = msg.content.ename + ': ' + msg.content.evalue + '\\n' +
                                                 msg.content.traceback.join('\\n');
            }};
            let timer;
            const late = new Promise((resolve) => {{ timer = setTimeout(() => resolve('late'), timeoutMs); }});
            const how = await Promise.race([future.done.then(() => 'done'), late]);
            clearTimeout(timer);
            return {{out, error, late: how === 'late', status: kernel.status,
                     connection: kernel.connectionStatus}};
        }}""",
        [code, timeout_s * 1000],
    )
    if result["error"]:
        raise AssertionError(f"kernel code failed:\n{code}\n{result['error']}")
    if result["late"]:
        raise AssertionError(
            f"no reply from the kernel within {timeout_s:.0f} s (kernel {result['status']}, "
            f"connection {result['connection']}; output so far {result['out']!r}) to:\n{code}")
    return result["out"]


def wait_kernel_output(page, code: str, expected: str, timeout_s: float = 10.0) -> str:
    """Run ``code`` in the kernel until it prints ``expected`` (stripped); return the last output.

    The widget front end sends at most one pending update per widget and the
    rest once the kernel has answered, so what the kernel sees lags the page a
    little after fast input.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        out = kernel_eval(page, code).strip()
        if out == expected or time.monotonic() > deadline:
            return out
        page.wait_for_timeout(100)


def threejs_views(page):
    """Locator of every pythreejs renderer view in the open notebook."""
    return page.locator(THREEJS_VIEW)


def pixels(locator, save: Path | None = None) -> np.ndarray:
    """The element's pixels from a screenshot, shape (height, width, 4) uint8.

    With ``save``, the screenshot is also written there (a test artefact).
    """
    locator.scroll_into_view_if_needed()
    data = locator.screenshot(animations="allow")
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        save.write_bytes(data)
    return decode_png(data)


def is_blank(image: np.ndarray) -> bool:
    """True when (almost) every pixel has the same colour: nothing was drawn.

    A pixel counts as drawn when it differs from the median colour by more than
    12 levels in some channel; fewer than 0.2 % drawn pixels is blank.
    """
    rgb = image[..., :3].reshape(-1, 3).astype(np.int16)
    background = np.median(rgb, axis=0)
    differs = np.abs(rgb - background).max(axis=1) > 12
    return bool(differs.mean() < 0.002)


def wait_for_change(page, view, before: np.ndarray, timeout_s: float, threshold: float = 0.002) -> float:
    """Shoot ``view`` every 0.5 s until more than ``threshold`` of it differs from
    ``before`` or ``timeout_s`` passes; returns the last changed fraction. Software
    WebGL on a busy machine may draw a frame only every few hundred ms."""
    changed = 0.0
    for _ in range(max(1, int(timeout_s / 0.5))):
        page.wait_for_timeout(500)
        changed = changed_fraction(before, pixels(view))
        if changed > threshold:
            break
    return changed


def changed_fraction(before: np.ndarray, after: np.ndarray) -> float:
    """Share of pixels whose colour changed by more than a little between two shots."""
    if before.shape != after.shape:
        return 1.0
    delta = np.abs(before[..., :3].astype(np.int16) - after[..., :3].astype(np.int16)).max(axis=-1)
    return float((delta > 12).mean())


def save_screenshot(page, folder: Path, name: str, full_page: bool = False) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    page.screenshot(path=str(path), full_page=full_page)
    return path


@dataclass
class NotebookRun:
    """What running one notebook in the browser showed."""

    name: str
    seconds: float  # run-all-cells until the last cell finished
    errors: list[str] = field(default_factory=list)  # error outputs, widgets that failed
    console_errors: list[str] = field(default_factory=list)  # not on the harmless list
    blank_views: list[int] = field(default_factory=list)  # indices of blank 3D views
    n_views: int = 0
    hidden_views: list[int] = field(default_factory=list)  # not on screen (another step)
    screenshots: list[Path] = field(default_factory=list)


def run_notebook(page, server, notebook: str, artifacts: Path, settle_ms: int = 1500,
                 timeout_s: float = 120.0) -> NotebookRun:
    """Open ``notebook``, run all cells, and check what it shows.

    Saves a screenshot of the page and one of every 3D view to ``artifacts``
    (named after the notebook), and returns the errors and blank views found.
    """
    open_notebook(page, server, notebook, timeout_s)
    seconds = run_all_cells(page, timeout_s)
    page.wait_for_timeout(settle_ms)  # widget views render after the last reply
    stem = Path(notebook).stem
    run = NotebookRun(name=notebook, seconds=seconds, errors=error_outputs(page),
                      console_errors=page.console_log.errors())
    views = threejs_views(page)
    run.n_views = views.count()
    for index in range(run.n_views):
        view = views.nth(index)
        if not view.is_visible():
            # In a panel that is not shown (the app's steps are a Stack): the
            # test that opens that step checks it.
            run.hidden_views.append(index)
            continue
        path = artifacts / f"{stem}-view{index}.png"
        image = pixels(view, save=path)  # one screenshot: checked and kept
        run.screenshots.append(path)
        if is_blank(image):
            run.blank_views.append(index)
    run.screenshots.insert(0, save_screenshot(page, artifacts, stem))
    return run


# In-page latency measurement: remember a view's pixels, then time (from the
# browser's own input-event timestamp) until a frame shows different pixels.
_ARM_JS = """(index) => {
    const view = document.querySelectorAll(%r)[index];
    const source = () => view.querySelector('canvas') || view.querySelector('img');
    const shrink = document.createElement('canvas');
    shrink.width = 160; shrink.height = 120;
    const context = shrink.getContext('2d', {willReadFrequently: true});
    const grab = () => { context.clearRect(0, 0, 160, 120);
                         context.drawImage(source(), 0, 0, 160, 120);
                         return context.getImageData(0, 0, 160, 120).data; };
    const probe = {baseline: grab(), inputAt: null, grab};
    const onInput = (event) => { if (probe.inputAt === null) probe.inputAt = event.timeStamp; };
    for (const kind of ['keydown', 'pointerdown', 'input'])
        document.addEventListener(kind, onInput, {capture: true, once: true});
    window.__latencyProbe = probe;
}""" % THREEJS_VIEW

_WAIT_JS = """(timeoutMs) => new Promise((resolve) => {
    const probe = window.__latencyProbe;
    const start = performance.now();
    const tick = (now) => {
        const data = probe.grab();
        let changed = 0;
        for (let i = 0; i < data.length; i += 4)
            if (Math.abs(data[i] - probe.baseline[i]) + Math.abs(data[i + 1] - probe.baseline[i + 1]) +
                Math.abs(data[i + 2] - probe.baseline[i + 2]) > 24) changed++;
        if (probe.inputAt !== null && changed > 20) resolve(now - probe.inputAt);
        else if (now - start > timeoutMs) resolve(null);
        else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
})"""


def time_view_update(page, view_index: int, act, timeout_ms: float = 5000.0) -> float | None:
    """Milliseconds from the user's input in ``act()`` to a frame where view ``view_index`` changed.

    ``act`` performs the input through Playwright (a key press on a slider
    handle, a click); the clock starts at that input event's timestamp in the
    page and stops at the first animation frame whose pixels differ from
    before. Returns None when nothing changed within ``timeout_ms``.
    """
    page.evaluate(_ARM_JS, view_index)
    act()
    return page.evaluate(_WAIT_JS, timeout_ms)


# The plots too: every visible bqplot figure's paths are remembered, and the time
# (same clock as the input event) at which each figure first shows a path whose
# shape differs (a new "d", or a new path) is kept.
_ARM_PLOTS_JS = """() => {
    const figures = [...document.querySelectorAll('.bqplot.figure')].filter((f) => f.offsetParent !== null);
    const shapes = (figure) => [...figure.querySelectorAll('path')].map((p) => p.getAttribute('d') || '');
    const probe = {changedAt: figures.map(() => null), observers: []};
    figures.forEach((figure, index) => {
        const before = new Set(shapes(figure));
        const observer = new MutationObserver(() => {
            if (probe.changedAt[index] !== null) return;
            if (shapes(figure).some((d) => !before.has(d))) {
                probe.changedAt[index] = performance.now();
                observer.disconnect();
            }
        });
        observer.observe(figure, {attributes: true, attributeFilter: ['d'], childList: true, subtree: true});
        probe.observers.push(observer);
    });
    window.__plotProbe = probe;
    return figures.length;
}"""

_WAIT_PLOTS_JS = """(timeoutMs) => new Promise((resolve) => {
    const probe = window.__plotProbe, start = performance.now();
    const inputAt = window.__latencyProbe.inputAt;
    const tick = () => {
        const done = probe.changedAt.every((t) => t !== null);
        if (done || performance.now() - start > timeoutMs) {
            probe.observers.forEach((o) => o.disconnect());
            resolve(probe.changedAt.map((t) => (t === null || inputAt === null) ? null : t - inputAt));
        } else setTimeout(tick, 10);
    };
    tick();
})"""


def time_view_and_plots_update(page, view_index: int, act, timeout_ms: float = 5000.0):
    """``time_view_update`` for the 3D view, and the milliseconds from the same
    input until each plot on the screen showed a changed line (None: it did not
    change within ``timeout_ms``). Returns (view ms or None, [plot ms or None, ...])."""
    page.evaluate(_ARM_JS, view_index)
    page.evaluate(_ARM_PLOTS_JS)
    act()
    view = page.evaluate(_WAIT_JS, timeout_ms)
    return view, page.evaluate(_WAIT_PLOTS_JS, timeout_ms)


def slider(page, description: str):
    """The handle of the visible ipywidgets slider labelled exactly ``description``."""
    label = page.locator(".widget-label", has_text=re.compile(rf"^\s*{re.escape(description)}\s*$"))
    box = page.locator(".widget-slider:visible", has=label)
    return box.locator(".noUi-handle").first


def slider_value(handle) -> float:
    return float(handle.get_attribute("aria-valuenow"))


# A widget model's three.js object, looked up through the page's widget manager
# (the renderer of any widget output holds it), kept in window.__models by id.
_MODEL_JS = """async (modelId) => {
    const panel = window.jupyterapp.shell.currentWidget;
    const find = (w) => {
        if (w._manager && w._manager.promise) return w;
        for (const child of (w.widgets || [])) { const found = find(child); if (found) return found; }
        return null;
    };
    let renderer = null;
    for (const cell of panel.content.widgets) {
        if (cell.outputArea && (renderer = find(cell.outputArea))) break;
    }
    if (!renderer) throw new Error('no widget output on the page');
    %s
    const manager = await within(renderer._manager.promise, 30000, 'the widget manager');
    const model = await within(manager.get_model(modelId), 30000, 'the widget model ' + modelId);
    await within(model.initPromise, 30000, 'the widget ' + modelId);
    window.__models = window.__models || {};
    window.__models[modelId] = model;
    return !!model.obj;
}""" % _WITHIN_JS

# What an AnimationAction shows: its three.js time at the last frame the browser
# drew, and that frame's wall-clock time (the action's own clock, performance.now
# based, as epoch milliseconds: comparable with the kernel's time.time()).
_ACTION_TIME_JS = """(modelId) => {
    const model = window.__models[modelId];
    return {time: model.obj.time, wall: performance.timeOrigin + model.timer.oldTime,
            running: model.obj.isRunning(), timeScale: model.obj.timeScale};
}"""


def widget_object(page, model_id: str) -> bool:
    """Make the three.js object of widget ``model_id`` readable by ``action_time``."""
    return bool(page.evaluate(_MODEL_JS, model_id))


def action_time(page, model_id: str) -> dict:
    """``time`` (s) the AnimationAction ``model_id`` showed at its last frame and that
    frame's ``wall`` clock (ms since the epoch); ``widget_object`` first."""
    return page.evaluate(_ACTION_TIME_JS, model_id)
