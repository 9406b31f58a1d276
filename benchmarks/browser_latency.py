"""Browser benchmark of the workbench, in a real JupyterLab and headless Debian
Chromium. Four medians, each over at least ten changes (``--presses``):

1. notebook 00 from a cold kernel: open it (a new kernel starts), run all cells,
   until the last cell has finished (target < 12 s);
2. an order change -> updated 3D view and plots: from the input event (a key
   on the B, duration or start slider, a new group in the dropdown, a click on
   another method) to the first animation frame whose pixels differ, with the
   Exaggerate step's view held at the frame where the exaggeration peaks, so
   only the update can alter the picture, and to the moment both plots of the
   step (F(t) and the speeds) show a changed line: the later of the two
   (target < 200 ms; the view alone is printed too);
3. the Mesh step's F slider -> updated mesh view, the same way (target < 50 ms);
4. a gesture's release in the live loop -> the exaggerated motion playing: from
   the kernel's release (its wall clock, time.time()) to the first browser frame
   in which the running action samples the new keyframes (written into its
   tracks' arrays in place, ``workbench.ui.pageanimation``; the page's clock,
   same machine) (target < 300 ms). The gestures come from the simulated remote, on
   limb groups that move in the clip (an order on a still limb changes no
   keyframe; it is applied, the status line says so, and it is not timed).

For scale, the same slider measurement on the harness's one-sphere scene
(tests/browser/test_harness.py) gives the floor any widget update pays here.

Run:  .venv/bin/python benchmarks/browser_latency.py [--presses 10]
Prints the numbers and exits 1 when a target is missed (2 when Chromium or
playwright is missing).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

import nbformat  # noqa: E402

from tests.browser import lab, session  # noqa: E402
from tests.browser.test_harness import SCENE  # noqa: E402
from tests.browser.server import chromium_missing, launch_chromium, recorded_page, start_lab  # noqa: E402

COLD_TARGET_S = 12.0
ORDER_TARGET_MS = 200.0
SLIDER_TARGET_MS = 50.0
RELEASE_TARGET_MS = 300.0

_HOLD_AT_PEAK = """
_p = app.panel("exaggerate")
_r = app.state.result
_p.view.playhead.pause()
_p.view.playhead.seek(float(_r.fade.argmax() * _r.frame_time))
"""

# Wait (in the page) until a running action of the live view's mixer samples new
# keyframes (an interpolant whose keyframe values differ from those it held when
# armed: they are written into its arrays in place; a new action counts too):
# resolves with the page's wall clock (ms) of that frame.
_NEW_ACTION_JS = """([mixerId, timeoutMs]) => new Promise((resolve) => {
    const mixer = window.__models[mixerId].obj;
    const arrays = (action) => action._interpolants.map((i) => i.sampleValues);
    const before = new Map(mixer._actions.map((a) => [a, arrays(a).map((values) => values.slice())]));
    const differs = (values, old) => values.length !== old.length || values.some((v, i) => v !== old[i]);
    const start = performance.now();
    const fresh = (a) => a.isRunning() && (!before.has(a) ||
        arrays(a).some((values, i) => differs(values, before.get(a)[i])));
    const tick = () => {
        if (mixer._actions.some(fresh)) resolve(performance.timeOrigin + performance.now());
        else if (performance.now() - start > timeoutMs) resolve(null);
        else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
}).then((wall) => { window.__newAction = wall; })"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--presses", type=int, default=10, help="changes of each kind to time (default 10)")
    args = parser.parse_args(argv)
    reason = chromium_missing()
    if reason:
        print(reason, file=sys.stderr)
        return 2
    artifacts = PROJECT_ROOT / "test-artifacts" / "benchmark"
    with tempfile.TemporaryDirectory() as base, start_lab(Path(base), artifacts) as server, \
            launch_chromium() as browser, recorded_page(browser) as page:
        start = time.monotonic()
        lab.open_notebook(page, server, session.NOTEBOOK)
        opened = time.monotonic() - start
        ran = lab.run_all_cells(page, timeout_s=120)
        cold = time.monotonic() - start
        print(f"notebook 00, cold kernel: kernel ready after {opened:.1f} s, cells ran in {ran:.1f} s, "
              f"total {cold:.1f} s (target < {COLD_TARGET_S:.0f} s)")
        errors = lab.error_outputs(page)
        if errors:
            print("notebook 00 errors:", *errors, sep="\n  ", file=sys.stderr)
            return 1

        order = order_changes(page, args.presses)

        view, handle = session.open_mesh_step(page)
        latencies = []
        for step in range(args.presses):
            session.pause_mesh(page)
            key = "End" if step % 2 == 0 else "Home"  # F to 3.3, then to 1.2: a visible change
            latency = lab.time_view_update(page, view, lambda: handle.press(key), timeout_ms=5000)
            latencies.append(float("inf") if latency is None else latency)
            lab.wait_kernel_idle(page)
        lab.save_screenshot(page, artifacts, "workbench-mesh")
        median = report("slider F -> updated mesh view", latencies, SLIDER_TARGET_MS)

        release = live_releases(page, args.presses)

        floor = scene_floor(page, server, args.presses)
        report("harness sphere scene, slider -> updated view (the floor)", floor, None)
    met = (cold < COLD_TARGET_S and order < ORDER_TARGET_MS and median < SLIDER_TARGET_MS
           and release < RELEASE_TARGET_MS)
    return 0 if met else 1


def order_changes(page, presses: int) -> float:
    """B, duration, start, group and method, ``presses`` changes each, on the
    Exaggerate step's held view; prints each median and returns the overall one."""
    session.open_step(page, session.EXAGGERATE_STEP)
    view = session.visible_view_indices(page)[0]
    everything = []

    def measure(what, act):
        views, both = [], []
        for step in range(presses):
            lab.kernel_eval(page, _HOLD_AT_PEAK)
            lab.wait_kernel_idle(page)
            page.wait_for_timeout(300)
            shown, plots = lab.time_view_and_plots_update(page, view, lambda: act(step), timeout_ms=5000)
            shown = float("inf") if shown is None else shown
            views.append(shown)
            if len(plots) != 2:
                raise RuntimeError(f"the Exaggerate step shows {len(plots)} plots, not F(t) and the speeds")
            # both plots redraw on every order change; one that did not (in 5 s) counts as never
            both.append(max([shown, *(float("inf") if p is None else p for p in plots)]))
            lab.wait_kernel_idle(page)
        report(f"order change ({what}) -> updated 3D view", views, None)
        report(f"order change ({what}) -> updated 3D view and both plots", both, ORDER_TARGET_MS)
        everything.extend(both)

    for description, keys in (("magnitude B", ("PageUp", "PageDown")),
                              ("duration (s)", ("PageDown", "PageUp")),
                              ("start (s)", ("PageUp", "PageDown"))):
        handle = lab.slider(page, description)
        handle.focus()
        # Page Up / Page Down: five steps of the slider, a visible difference (B by 0.25)
        measure(description, lambda step, handle=handle, keys=keys: handle.press(keys[step % 2]))
    group = page.locator(".widget-dropdown:visible", has=page.locator(".widget-label", has_text="group"))
    measure("group", lambda step: group.locator("select").select_option(
        label="left_arm" if step % 2 == 0 else "right_arm"))
    lab.kernel_eval(page, "app.state.order_group = 'right_arm'")
    methods = ("Cartoon Animation Filter", "Paper: velocity curve")
    measure("method", lambda step: page.locator(".widget-toggle-buttons:visible button",
                                                has_text=methods[step % 2]).first.click())
    return report("any order change -> updated 3D view and both plots", everything, ORDER_TARGET_MS)


def live_releases(page, presses: int) -> float:
    """Train the recogniser, open the Live step on the wave, perform ``presses``
    simulated gestures; release -> new motion playing, per gesture."""
    session.train_quickly(page)
    session.open_live_step(page)
    mixer = lab.kernel_eval(page, "print(app.panel('live').live.view.stage.mixer.model_id)").strip()
    lab.widget_object(page, mixer)
    # The gestures whose limb groups move in the wave (the right arm, the upper body); the
    # left-arm ones (swipe_left, pull) are applied there but change nothing, and say so.
    gestures = ("swipe_right", "push", "swipe_up", "swipe_right", "push")
    latencies, kernel_ms = [], []
    for step in range(presses):
        page.evaluate("() => { window.__newAction = undefined; }")
        page.evaluate(f"(args) => {{ ({_NEW_ACTION_JS})(args); }}", [mixer, 15000])
        out = lab.kernel_eval(page, f"_l = app.panel('live').live\n"
                                    f"_r = _l.perform_simulated({gestures[step % 5]!r}, seed={200 + step}, wait=True)\n"
                                    "from workbench.ui.live import STILL_FRACTION, figure_height\n"
                                    "print(_r.wall * 1000, _r.kernel_s * 1000, _r.order is not None,\n"
                                    "      _r.change >= STILL_FRACTION * figure_height(_l.performance.original))", 60)
        wall_ms, kernel, applied, visible = out.split()
        page.wait_for_function("() => window.__newAction !== undefined", timeout=20_000)
        shown = page.evaluate("() => window.__newAction")
        if applied != "True":
            print(f"  gesture {step}: not recognised or not applied, skipped")
            continue
        if visible != "True":  # its limb group does not move then: no keyframe changes (the status says so)
            print(f"  gesture {step}: applied to a limb that does not move then, nothing to show, skipped")
            continue
        latencies.append(float("inf") if shown is None else shown - float(wall_ms))
        kernel_ms.append(float(kernel))
        lab.wait_kernel_idle(page)
    lab.save_screenshot(page, PROJECT_ROOT / "test-artifacts" / "benchmark", "workbench-live")
    print(f"  kernel share (recognise, measure, exaggerate, ground, send): median "
          f"{statistics.median(kernel_ms):.0f} ms")
    return report("gesture release -> exaggerated motion playing", latencies, RELEASE_TARGET_MS)


def report(what: str, latencies: list[float], target: float | None) -> float:
    """Print median and worst; a press whose view never changed (in 5 s) counts as infinite."""
    median, worst = statistics.median(latencies), max(latencies)
    goal = f" (target < {target:.0f} ms)" if target else ""
    missed = sum(value == float("inf") for value in latencies)
    print(f"{what}: median {median:.0f} ms, worst {worst:.0f} ms over {len(latencies)} presses{goal}; "
          f"all: {', '.join(f'{value:.0f}' for value in latencies)}"
          + (f"; {missed} presses showed no change within 5 s" if missed else ""))
    return median


def scene_floor(page, server, presses: int) -> list[float]:
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell(SCENE)]
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(notebook, server.notebooks / "harness_scene.ipynb")
    lab.open_notebook(page, server, "harness_scene.ipynb")
    lab.run_all_cells(page)
    page.wait_for_timeout(1000)
    handle = lab.slider(page, "ball size")
    handle.focus()
    latencies = []
    for step in range(presses):
        key = "ArrowRight" if step % 2 == 0 else "ArrowLeft"
        latency = lab.time_view_update(page, 0, lambda: handle.press(key), timeout_ms=5000)
        latencies.append(float("inf") if latency is None else latency)
        page.wait_for_timeout(100)
    return latencies


if __name__ == "__main__":
    sys.exit(main())
