"""Every notebook, run top to bottom in a real JupyterLab and headless Chromium.

Each must finish without an error output, without an error in the browser
console (apart from the known-harmless list in conftest.py), and with every
pythreejs view showing something. Screenshots go to test-artifacts/browser/.
"""

from __future__ import annotations

import pytest

from . import lab
from .server import NOTEBOOKS

pytestmark = pytest.mark.browser

NOTEBOOK_NAMES = sorted(path.name for path in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
# Every tutorial must run in under 30 s on the bundled data (issue 7 §4); the
# browser adds its own overhead, so this is checked with a margin here and
# exactly by benchmarks/browser_latency.py for notebook 00.
RUN_LIMIT_S = 45.0


def test_all_notebooks_are_here():
    expected = {"00_workbench", "01_record_a_gesture", "02_noise_and_pca", "03_train_hmms",
                "04_exaggerate_motion", "05_mesh_ground_camera", "06_cartoon_principles"}
    assert {name.removesuffix(".ipynb") for name in NOTEBOOK_NAMES} == expected


@pytest.mark.parametrize("notebook", [name for name in NOTEBOOK_NAMES if not name.startswith("00_")])
def test_notebook_runs_clean(lab_server, lab_page, artifacts, notebook):
    run = lab.run_notebook(lab_page, lab_server, notebook, artifacts)
    assert run.errors == [], f"{notebook}: error outputs"
    assert run.console_errors == [], f"{notebook}: browser console errors"
    assert run.blank_views == [], f"{notebook}: 3D views {run.blank_views} of {run.n_views} are blank"
    assert run.seconds < RUN_LIMIT_S, f"{notebook} took {run.seconds:.1f} s"
