"""Browser benchmark of the workbench (issue 7 §8), in a real JupyterLab and
headless Debian Chromium:

1. notebook 00 from a cold kernel: open it (a new kernel starts), run all cells,
   until the last cell has finished (target < 30 s);
2. slider change -> updated 3D view: from the key press on the Mesh step's
   expansion-factor slider F (the browser's own event timestamp; the key moves F
   between the ends of its range) to the first animation frame whose pixels
   differ, with the animation frozen where the exaggeration peaks, so only the
   update can alter the picture (target < 150 ms). Median and worst of several
   presses;
3. for scale, the same measurement on the harness's one-sphere scene
   (tests/browser/test_harness.py): a kernel round trip and one WebGL frame,
   the floor any widget update pays on this machine.

Run:  .venv/bin/python benchmarks/browser_latency.py [--presses 8]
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

COLD_TARGET_S = 30.0
SLIDER_TARGET_MS = 150.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--presses", type=int, default=8, help="slider steps to time (default 8)")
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

        floor = scene_floor(page, server, args.presses)
        report("harness sphere scene, slider -> updated view (the floor)", floor, None)
    return 0 if cold < COLD_TARGET_S and median < SLIDER_TARGET_MS else 1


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
