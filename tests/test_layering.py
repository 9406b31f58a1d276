"""The numpy stages never import the widget stack; only workbench.ui does."""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys

import workbench

WIDGET_MODULES = ("ipywidgets", "pythreejs", "bqplot", "ipympl", "ipycanvas", "traittypes")


def _stage_modules() -> list[str]:
    names = ["workbench"]
    for info in pkgutil.walk_packages(workbench.__path__, prefix="workbench."):
        if info.name == "workbench.ui" or info.name.startswith("workbench.ui."):
            continue
        names.append(info.name)
    return names


def test_stages_do_not_import_widgets():
    modules = _stage_modules()
    code = (
        "import importlib, json, sys\n"
        f"for name in {modules!r}:\n"
        "    importlib.import_module(name)\n"
        f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {WIDGET_MODULES!r})))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == [], f"non-UI stages imported widget modules: {out.stdout}"


def test_import_workbench_is_light():
    code = "import sys, workbench; print(sorted(m for m in ('scipy', 'sklearn', 'ipywidgets') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_lazy_public_names_resolve():
    for name in workbench._PUBLIC:
        module_name = workbench._PUBLIC[name]
        __import__(module_name)
        assert getattr(workbench, name).__name__ == name
