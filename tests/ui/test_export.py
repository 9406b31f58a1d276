"""The standalone page: every widget it shows can be rebuilt from what it carries."""

from __future__ import annotations

import json
import re

import ipywidgets as widgets
import numpy as np
import pytest

from workbench.ui import plots
from workbench.ui.export import MissingAssets, asset_paths, standalone_html, widget_state
from workbench.ui.view3d import MeshView, SkeletonView


def _page_state(page: str) -> dict:
    return json.loads(re.search(r'widget-state\+json">\n(.*?)\n</script>', page, re.S).group(1))["state"]


def _references(value):
    if isinstance(value, str) and value.startswith("IPY_MODEL_"):
        yield value[len("IPY_MODEL_"):]
    elif isinstance(value, list):
        for item in value:
            yield from _references(item)
    elif isinstance(value, dict):
        for item in value.values():
            yield from _references(item)


@pytest.fixture
def assets():
    try:
        return asset_paths()
    except MissingAssets as error:
        pytest.skip(str(error))


def _scene():
    rng = np.random.default_rng(0)
    skeleton = SkeletonView(320, 240, "skeleton")
    positions = np.cumsum(rng.normal(scale=0.1, size=(20, 4, 3)), axis=0)
    skeleton.show(positions, 1 / 30, [-1, 0, 1, 2], ghost=positions * 0.9, trail_points=[3])
    mesh = MeshView(320, 240, "mesh")
    square = {"name": "seg", "vertices": np.eye(3), "normals": np.eye(3), "faces": np.array([[0, 1, 2]]),
              "morph_targets": [np.eye(3) * 2, np.eye(3) * 3]}
    mesh.build([square])
    figure, lines = plots.line_plot("plot", "t", "y", ["a", "b"])
    plots.set_lines(lines, np.arange(3), np.ones((2, 3)))
    from ipycanvas import Canvas

    return widgets.VBox([skeleton.widget, mesh.widget, figure, Canvas(width=10, height=10)])


def test_page_carries_every_model_and_every_module(assets, tmp_path):
    view = _scene()
    page = standalone_html(view, tmp_path / "page.html").read_text(encoding="utf-8")
    state = _page_state(page)
    missing = {ref for entry in state.values() for ref in _references(entry["state"])} - set(state)
    assert not missing  # morph attributes nested in dict -> list are included too
    modules = {entry["model_module"] for entry in state.values()}
    assert "anywidget" not in modules  # the wheel zoom needs a kernel: left out of the page
    assert "jupyter-threejs" in modules and "bqplot" in modules
    for module in modules:
        assert f'define("{module}"' in page, f"{module} is not defined on the page"
    assert not re.search(r"<script[^>]+src=", page) and "cdn.jsdelivr" not in page.split("</head>")[1]
    assert "data:font/woff2;base64," in page  # the icon font travels with the page


def test_widget_state_follows_nested_references():
    mesh = MeshView(100, 100)
    mesh.build([{"name": "seg", "vertices": np.eye(3), "normals": np.eye(3), "faces": np.array([[0, 1, 2]]),
                 "morph_targets": [np.eye(3) * 2]}])
    target = mesh.meshes["seg"].geometry.morphAttributes["position"][0]
    assert target.model_id in widget_state([mesh.widget])


def test_page_is_multisampled_even_when_the_notebook_draws_in_software(assets, tmp_path):
    from workbench.ui import graphics

    view = _scene()
    graphics.set_multisampling(False)  # as after the page reported SwiftShader
    try:
        page = standalone_html(view, tmp_path / "page.html").read_text(encoding="utf-8")
    finally:
        graphics.set_multisampling(True)
    renderers = [entry["state"] for entry in _page_state(page).values() if entry["model_name"] == "RendererModel"]
    assert len(renderers) == 2 and all(state["_antialias"] is True for state in renderers)
