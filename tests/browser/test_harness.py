"""The browser harness checked on a tiny pythreejs scene, apart from the app.

If these fail, the machinery (JupyterLab, Chromium's WebGL, the pixel checks)
is broken, not the workbench: a lit sphere must show, an empty scene must be
seen as blank, a slider must change the picture, and a playing AnimationAction
must change it over time.
"""

from __future__ import annotations

import nbformat
import pytest

from . import lab

pytestmark = pytest.mark.browser

SCENE = r"""
import ipywidgets as widgets
import numpy as np
import pythreejs as three

ball = three.Mesh(three.SphereGeometry(1, 32, 16), three.MeshStandardMaterial(color='red'))
camera = three.PerspectiveCamera(position=[0, 0, 6], aspect=320 / 240,
                                 children=[three.DirectionalLight(intensity=1, position=[3, 5, 1])])
scene = three.Scene(children=[ball, camera, three.AmbientLight(intensity=0.5)])
view = three.Renderer(scene=scene, camera=camera, width=320, height=240,
                      controls=[three.OrbitControls(controlling=camera)])
size = widgets.FloatSlider(value=1.0, min=0.2, max=2.0, step=0.1, description='ball size')
size.observe(lambda change: setattr(ball, 'scale', (change.new,) * 3), 'value')
track = three.VectorKeyframeTrack(name='.position', times=np.array([0.0, 1.0, 2.0], 'float32'),
                                  values=np.array([-2, 0, 0, 2, 0, 0, -2, 0, 0], 'float32'))
action = three.AnimationAction(three.AnimationMixer(ball), three.AnimationClip(tracks=[track]), ball)
empty_camera = three.PerspectiveCamera(position=[0, 0, 5], aspect=160 / 120)
empty = three.Renderer(scene=three.Scene(children=[empty_camera]), camera=empty_camera, width=160, height=120)
widgets.VBox([size, view, action, empty])
"""


@pytest.fixture(scope="module")
def scene_notebook(lab_server) -> str:
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell(SCENE)]
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(notebook, lab_server.notebooks / "harness_scene.ipynb")
    return "harness_scene.ipynb"


def test_scene_renders_and_reacts(lab_server, lab_page, artifacts, scene_notebook):
    run = lab.run_notebook(lab_page, lab_server, scene_notebook, artifacts)
    assert run.errors == []
    assert run.console_errors == []
    assert run.n_views == 2
    # The sphere is drawn; the empty scene is recognised as blank.
    assert run.blank_views == [1]

    view = lab.threejs_views(lab_page).nth(0)
    before = lab.pixels(view)
    handle = lab.slider(lab_page, "ball size")
    handle.focus()
    for _ in range(5):
        handle.press("ArrowRight")
    assert lab.wait_kernel_output(lab_page, "print(size.value)", "1.5") == "1.5"
    lab_page.wait_for_timeout(500)
    assert lab.changed_fraction(before, lab.pixels(view)) > 0.01

    # The in-page clock sees the next slider step reach the picture.
    latency = lab.time_view_update(lab_page, 0, lambda: handle.press("ArrowRight"))
    assert latency is not None and 0 < latency < 5000

    lab_page.locator("button:has(i.fa-play)").first.click()
    lab_page.wait_for_timeout(300)
    first = lab.pixels(view)
    lab_page.wait_for_timeout(500)
    assert lab.changed_fraction(first, lab.pixels(view)) > 0.01
