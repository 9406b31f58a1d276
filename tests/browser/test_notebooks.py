"""Every notebook, run top to bottom in a real JupyterLab and headless Chromium.

Each must finish without an error output, without an error in the browser
console (apart from the known-harmless list in conftest.py), and with every
pythreejs view showing something. Screenshots go to test-artifacts/browser/.
"""

from __future__ import annotations

import json

import pytest

from . import lab
from .server import NOTEBOOKS, recorded_page

pytestmark = pytest.mark.browser

NOTEBOOK_NAMES = sorted(path.name for path in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
# How long each notebook took in the browser goes to this file, for reading; the
# time target (every tutorial under 30 s on the bundled data) is measured by
# benchmarks/notebook_times.py, not asserted here, where a busy machine would
# fail it. A notebook that hangs still fails: run_notebook waits 120 s at most.
TIMES_FILE = "notebook_seconds.json"


def test_all_notebooks_are_here():
    expected = {"00_workbench", "01_record_a_gesture", "02_noise_and_pca", "03_train_hmms",
                "04_exaggerate_motion", "05_mesh_ground_camera", "06_cartoon_principles"}
    assert {name.removesuffix(".ipynb") for name in NOTEBOOK_NAMES} == expected


@pytest.mark.parametrize("notebook", [name for name in NOTEBOOK_NAMES if not name.startswith("00_")])
def test_notebook_runs_clean(lab_server, lab_page, artifacts, notebook):
    run = lab.run_notebook(lab_page, lab_server, notebook, artifacts)
    _remember_time(artifacts, notebook, run.seconds)
    assert run.errors == [], f"{notebook}: error outputs"
    assert run.console_errors == [], f"{notebook}: browser console errors"
    assert run.blank_views == [], f"{notebook}: 3D views {run.blank_views} of {run.n_views} are blank"


def _remember_time(artifacts, notebook: str, seconds: float) -> None:
    path = artifacts / TIMES_FILE
    times = json.loads(path.read_text()) if path.exists() else {}
    times[notebook] = round(seconds, 1)
    path.write_text(json.dumps(times, indent=1, sort_keys=True))


def _trust(server, notebook: str) -> None:
    """Sign ``notebook`` for the test server's user (its own Jupyter data folder)."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, JUPYTER_DATA_DIR=str(server.root.parent / "jupyter" / "data"))
    subprocess.run([sys.executable, "-m", "jupyter", "trust", str(server.notebooks / notebook)],
                   env=env, check=True, capture_output=True)


def test_the_stored_app_notebook_opens_showing_the_app(lab_server, lab_page, browser, artifacts):
    """Notebook 00 as stored, opened and not run. Trusted, its saved widget state
    draws the app: the step bar and the first step. Untrusted (as any notebook
    from disk), JupyterLab draws no widget: the app's output says what to do, not
    the widget's repr, and the first cell's still picture shows the app."""

    _trust(lab_server, "00_workbench.ipynb")  # before the server first reads it
    page = lab_page
    lab.open_notebook(page, lab_server, "00_workbench.ipynb")
    # By text: the accessibility tree of a restored (kernel-less) view is not relied on.
    output = page.locator(".jp-OutputArea-output").filter(
        has=page.locator("button.widget-button", has_text="Deform")).first
    output.wait_for(state="visible", timeout=90_000)
    assert output.locator("button.widget-button", has_text="Record").first.is_visible()
    assert output.locator("h3", has_text="Record a gesture").is_visible()
    assert "VBox(children" not in page.locator(".jp-Notebook").inner_text()
    lab.save_screenshot(page, artifacts, "00_workbench-stored")

    copy = "00_workbench_untrusted.ipynb"
    stored = json.loads((lab_server.notebooks / "00_workbench.ipynb").read_text())
    stored["metadata"]["copy_for_the_untrusted_check"] = True  # not the signed content
    (lab_server.notebooks / copy).write_text(json.dumps(stored))
    try:
        with recorded_page(browser, 1280, 800) as other:
            lab.open_notebook(other, lab_server, copy)
            other.locator(".jp-MarkdownOutput img").first.wait_for(state="visible", timeout=30_000)
            text = other.locator(".jp-Notebook").inner_text()
            assert "VBox(children" not in text and "run this cell" in text
            lab.save_screenshot(other, artifacts, "00_workbench-untrusted")
    finally:
        (lab_server.notebooks / copy).unlink()
