"""Where the workbench's bundled material is: sample data, tutorials, node tools.

The repository keeps ``sample_data/`` and ``notebooks/`` at its top level. The
package reaches them through two links, ``workbench/sample_data`` and
``workbench/notebooks`` (relative symbolic links to the top-level folders),
which setuptools follows when it builds the wheel: an installed wheel holds
real copies under ``workbench/``, and a checkout (editable install or
``PYTHONPATH``) sees the top-level folders through the links. Either way
:func:`importlib.resources.files` finds them, so the code and the tutorials
run from any folder. A clone made where git does not create symbolic links
(Windows without ``core.symlinks``) has small text files in their place; the
folders beside the package are used then.

Optional node tools (the Khronos glTF validator, the widget HTML manager that
standalone HTML pages inline) are looked for in the checkout's ``.node/``
(``make node-tools``) and in the user's data folder (``workbench node-tools``).
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

import platformdirs

__all__ = ["APP_NAME", "sample_data", "sample_clips", "sample_gestures", "notebooks", "checkout_root",
           "user_data_dir", "node_tools_dirs", "node_package", "node_tools_manifest", "node_tools_hint"]

APP_NAME = "cartoon-motion-workbench"
_PACKAGE = Path(__file__).resolve().parent


def _bundled(name: str) -> Path:
    """The bundled folder ``name`` as a real directory."""
    folder = files("workbench") / name
    if isinstance(folder, Path) and folder.is_dir():
        return folder.resolve()
    beside = _PACKAGE.parent / name  # a checkout without symbolic links
    if beside.is_dir():
        return beside
    raise FileNotFoundError(f"the workbench's bundled {name}/ folder is missing from {_PACKAGE} "
                            f"(reinstall the package: pip install --force-reinstall {APP_NAME})")


def sample_data() -> Path:
    """The bundled sample data: ``clips/`` (BVH) and ``gestures/`` (a vocabulary)."""
    return _bundled("sample_data")


def sample_clips() -> Path:
    """The bundled BVH clips (walk, wave, punch, kick)."""
    return sample_data() / "clips"


def sample_gestures() -> Path:
    """The bundled gesture vocabulary (recordings and ``vocabulary.json``)."""
    return sample_data() / "gestures"


def notebooks() -> Path:
    """The bundled tutorials (``00_workbench.ipynb`` ... ``06_cartoon_principles.ipynb``)."""
    return _bundled("notebooks")


def checkout_root() -> Path | None:
    """The source checkout this package runs from, or None for an installed wheel.

    A checkout has ``pyproject.toml`` and ``notebooks/`` beside the package.
    """
    root = _PACKAGE.parent
    if (root / "pyproject.toml").is_file() and (root / "notebooks").is_dir():
        return root
    return None


def user_data_dir() -> Path:
    """The user's data folder for the workbench (platformdirs: XDG on Linux, the
    Application Support and AppData folders on macOS and Windows)."""
    return platformdirs.user_data_path(APP_NAME, appauthor=False)


def node_tools_dirs() -> list[Path]:
    """The ``node_modules`` folders searched for node tools, first match wins."""
    folders = []
    if os.environ.get("WORKBENCH_NODE_MODULES"):
        folders.append(Path(os.environ["WORKBENCH_NODE_MODULES"]))
    root = checkout_root()
    if root is not None:
        folders.append(root / ".node" / "node_modules")
    folders.append(user_data_dir() / "node" / "node_modules")
    return folders


def node_package(name: str) -> Path | None:
    """The installed npm package ``name`` (its folder), or None when it is not installed."""
    for folder in node_tools_dirs():
        if (folder / name / "package.json").is_file():
            return folder / name
    return None


def node_tools_manifest() -> tuple[Path, Path]:
    """The bundled ``package.json`` and ``package-lock.json`` that pin the node tools."""
    folder = files("workbench") / "node_tools"
    manifest = (Path(str(folder / "package.json")), Path(str(folder / "package-lock.json")))
    if not manifest[0].is_file():
        beside = _PACKAGE.parent
        manifest = (beside / "package.json", beside / "package-lock.json")
    return manifest


def node_tools_hint() -> str:
    """What to run to install the node tools, for messages beside what needs them."""
    if checkout_root() is not None:
        return "run `make node-tools` in the checkout (or `workbench node-tools`)"
    return "run `workbench node-tools` (it needs Node.js and npm), then try again"
