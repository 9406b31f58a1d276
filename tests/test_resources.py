"""The bundled material is found through the package, wherever the code runs
from; optional node tools that are missing are said in plain words."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from workbench import labserver, resources
from workbench.mesh import gltf
from workbench.ui import export


def test_bundled_folders_are_found_through_the_package():
    assert (resources.sample_clips() / "walk.bvh").is_file()
    assert (resources.sample_gestures() / "vocabulary.json").is_file()
    assert (resources.notebooks() / "00_workbench.ipynb").is_file()
    assert resources.sample_clips() == resources.sample_data() / "clips"


def test_found_from_another_folder(tmp_path):
    """Nothing depends on the current directory (a tutorial copied elsewhere runs)."""
    code = ("from workbench.resources import sample_clips, notebooks; "
            "print(sample_clips()); print(notebooks())")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == [str(resources.sample_clips()), str(resources.notebooks())]


def test_no_tutorial_reads_data_by_a_relative_path():
    for notebook in sorted(resources.notebooks().glob("*.ipynb")):
        code = "".join("".join(cell["source"]) for cell in json.loads(notebook.read_text())["cells"]
                       if cell["cell_type"] == "code")
        assert '".."' not in code and "../" not in code, notebook.name


def test_checkout_is_recognized():
    root = resources.checkout_root()
    assert root is not None and (root / "pyproject.toml").is_file()
    assert labserver.default_notebooks_dir() == root / "notebooks"


def test_user_data_dir_follows_the_platform(monkeypatch, tmp_path):
    import platformdirs

    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    expected = platformdirs.user_data_path(resources.APP_NAME, appauthor=False)
    assert resources.user_data_dir() == expected
    if sys.platform.startswith("linux"):
        assert expected == tmp_path / resources.APP_NAME


# ------------------------------------------------------------- tutorials copy

def _source(tmp_path):
    source = tmp_path / "bundled"
    source.mkdir()
    for name in ("00_a.ipynb", "01_b.ipynb"):
        (source / name).write_text(json.dumps({"cells": [], "name": name, "version": 1}))
    return source


def test_copy_tutorials_first_time_and_again(tmp_path):
    source, target = _source(tmp_path), tmp_path / "mine"
    assert labserver.copy_tutorials(target, source) == ["copied 00_a.ipynb", "copied 01_b.ipynb"]
    assert (target / "00_a.ipynb").read_bytes() == (source / "00_a.ipynb").read_bytes()
    assert labserver.copy_tutorials(target, source) == []


def test_an_unchanged_copy_is_brought_up_to_date(tmp_path):
    source, target = _source(tmp_path), tmp_path / "mine"
    labserver.copy_tutorials(target, source)
    (source / "00_a.ipynb").write_text('{"cells": [], "version": 2}')
    asked = []
    assert labserver.copy_tutorials(target, source, ask=asked.append) == ["updated 00_a.ipynb"]
    assert asked == [] and "version\": 2" in (target / "00_a.ipynb").read_text()


def test_an_edited_copy_is_never_replaced_without_asking(tmp_path):
    source, target = _source(tmp_path), tmp_path / "mine"
    labserver.copy_tutorials(target, source)
    (target / "00_a.ipynb").write_text('{"cells": ["my notes"]}')
    # The user's edit alone: nothing to offer, nothing touched.
    assert labserver.copy_tutorials(target, source, ask=lambda name: pytest.fail("asked")) == []
    # A new bundled version: asked; "no" keeps the user's file and puts the new one beside it.
    (source / "00_a.ipynb").write_text('{"cells": [], "version": 2}')
    changes = labserver.copy_tutorials(target, source, ask=lambda name: False)
    assert changes == ["kept your 00_a.ipynb; the new version is beside it as 00_a.new.ipynb"]
    assert "my notes" in (target / "00_a.ipynb").read_text()
    assert "version\": 2" in (target / "00_a.new.ipynb").read_text()
    # Offered once: the next start says nothing until there is another version.
    assert labserver.copy_tutorials(target, source, ask=lambda name: pytest.fail("asked")) == []
    # "yes" replaces it and keeps the user's version as a backup.
    (source / "00_a.ipynb").write_text('{"cells": [], "version": 3}')
    changes = labserver.copy_tutorials(target, source, ask=lambda name: True)
    assert changes == ["replaced 00_a.ipynb (your copy is 00_a.bak.ipynb)"]
    assert "my notes" in (target / "00_a.bak.ipynb").read_text()
    assert "version\": 3" in (target / "00_a.ipynb").read_text()


def test_lab_outside_a_checkout_serves_the_copy(monkeypatch, tmp_path):
    monkeypatch.setattr(resources, "checkout_root", lambda: None)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    target = labserver.default_notebooks_dir()
    assert target == tmp_path / resources.APP_NAME / "notebooks"
    command = labserver.lab_command(target, [])
    assert f"--ServerApp.root_dir={target}" in command and "--ServerApp.ip=localhost" in command
    assert not any("token" in part for part in command)


# ------------------------------------------------------------- optional node tools

def test_missing_validator_is_said_in_words(monkeypatch, tmp_path):
    monkeypatch.setattr(gltf, "node_package", lambda name: None)
    reason = gltf.validator_missing()
    assert "glTF validator is not installed" in reason and "node-tools" in reason
    glb = tmp_path / "walk.glb"
    glb.write_bytes(b"glTF")
    assert gltf.validation_summary(glb) == f"walk.glb was written but not checked: {reason}"
    monkeypatch.setattr(gltf.shutil, "which", lambda name: None)
    assert "needs Node.js" in gltf.validator_missing()


def test_outside_a_checkout_the_hint_is_the_workbench_command(monkeypatch):
    monkeypatch.setattr(resources, "checkout_root", lambda: None)
    assert resources.node_tools_hint().startswith("run `workbench node-tools`")


def test_node_tools_are_found_in_the_user_data_folder(monkeypatch, tmp_path):
    monkeypatch.setattr(resources, "checkout_root", lambda: None)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    monkeypatch.delenv("WORKBENCH_NODE_MODULES", raising=False)
    assert resources.node_package("gltf-validator") is None
    package = tmp_path / resources.APP_NAME / "node" / "node_modules" / "gltf-validator"
    package.mkdir(parents=True)
    (package / "package.json").write_text("{}")
    assert resources.node_package("gltf-validator") == package


def test_the_bundled_node_manifest_is_the_committed_one():
    package, lock = resources.node_tools_manifest()
    root = resources.checkout_root()
    assert package.read_bytes() == (root / "package.json").read_bytes()
    assert lock.read_bytes() == (root / "package-lock.json").read_bytes()


def test_install_node_tools_without_npm_says_what_to_install(monkeypatch, tmp_path):
    monkeypatch.setattr(labserver.shutil, "which", lambda name: None)
    with pytest.raises(FileNotFoundError, match="Node.js and npm"):
        labserver.install_node_tools(tmp_path)


def test_missing_html_assets_are_said_beside_the_button(monkeypatch, tmp_path):
    from workbench.ui.app import Workbench

    monkeypatch.setattr(export, "node_package", lambda name: None)
    assert "widget HTML manager" in export.assets_missing()
    camera = Workbench(recordings_dir=tmp_path / "recordings", realtime=False).panel("camera")
    button = camera.export_buttons["html"]
    assert button.disabled
    row = next(box for box in camera.widget.children[-1:] + tuple(_boxes(camera.widget))
               if button in getattr(box, "children", ()))
    assert camera.html_note in row.children  # beside the button
    assert "node-tools" in camera.html_note.value


def _boxes(widget):
    for child in getattr(widget, "children", ()):
        yield child
        yield from _boxes(child)


def test_html_button_is_enabled_when_the_assets_are_there(tmp_path):
    from workbench.ui.app import Workbench

    assert export.assets_missing() is None, "make node-tools installs the widget HTML manager"
    camera = Workbench(recordings_dir=tmp_path / "recordings", realtime=False).panel("camera")
    assert not camera.export_buttons["html"].disabled and camera.html_note.value == ""
