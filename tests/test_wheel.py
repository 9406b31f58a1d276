"""The wheel, installed in a fresh venv and run from a folder outside the checkout.

Built from a copy of the sources (the checkout is left as it is) with the
running environment's setuptools; the new venv takes its dependencies from the
running environment's site-packages through a ``.pth`` line, and the wheel is
installed with ``--no-deps --no-index``, so nothing is downloaded. With no
``PYTHONPATH`` and a working directory elsewhere, everything below uses only
what the wheel holds.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from conftest import PROJECT_ROOT, run_lab_and_list

SOURCES = ("pyproject.toml", "README.md", "LICENSE", "package.json", "package-lock.json",
           "workbench", "sample_data", "notebooks")
TUTORIAL = "02_noise_and_pca.ipynb"

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]


def _run(command, *, env, cwd, timeout=300) -> str:
    done = subprocess.run([str(part) for part in command], env=env, cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, check=False)
    assert done.returncode == 0, (f"{' '.join(map(str, command))} exited with {done.returncode}:\n"
                                  f"{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    return done.stdout


def _copy_sources(target: Path) -> Path:
    for name in SOURCES:
        path = PROJECT_ROOT / name
        if path.is_dir():
            shutil.copytree(path, target / name, symlinks=True,
                            ignore=shutil.ignore_patterns("__pycache__", ".ipynb_checkpoints", "*.egg-info"))
        else:
            target.mkdir(exist_ok=True)
            shutil.copy2(path, target / name)
    return target


def _fresh_venv(venv: Path, env) -> tuple[Path, Path]:
    """A venv without pip whose dependencies are this environment's; (its python, its site-packages)."""
    _run([sys.executable, "-m", "venv", "--without-pip", venv], env=env, cwd=venv.parent)
    python = venv / "bin" / "python"
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     env=env, cwd=venv.parent).strip())
    # The dependencies (and pip): this environment's site-packages, after the venv's own.
    (site / "_running_environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return python, site


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv python, environment, a working folder outside the checkout) with the wheel installed."""
    base = tmp_path_factory.mktemp("wheel")
    source = _copy_sources(base / "source")
    env = {key: value for key, value in os.environ.items() if key not in ("PYTHONPATH", "PYTHONHOME")}
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q",
          "-w", base / "dist", source], env=env, cwd=base)
    wheel = next((base / "dist").glob("cartoon_motion_workbench-*.whl"))
    venv = base / "venv"
    python, site = _fresh_venv(venv, env)
    _run([python, "-m", "pip", "install", "--no-deps", "--no-index", "--ignore-installed", "-q", wheel],
         env=env, cwd=base)
    elsewhere = base / "elsewhere"
    elsewhere.mkdir()
    env.update(XDG_DATA_HOME=str(base / "data"), WORKBENCH_RECORDINGS=str(base / "recordings"),
               JUPYTER_CONFIG_DIR=str(base / "jupyter" / "config"),
               JUPYTER_DATA_DIR=str(base / "jupyter" / "data"),
               JUPYTER_RUNTIME_DIR=str(base / "jupyter" / "runtime"), IPYTHONDIR=str(base / "ipython"),
               JUPYTER_PLATFORM_DIRS="1", PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}")
    env.pop("JUPYTER_PATH", None)
    return {"python": python, "bin": venv / "bin", "env": env, "cwd": elsewhere, "wheel": wheel,
            "site": site, "base": base}


def test_the_wheel_holds_the_bundled_material(installed):
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    for name in ("workbench/sample_data/clips/walk.bvh", "workbench/sample_data/gestures/vocabulary.json",
                 f"workbench/notebooks/{TUTORIAL}", "workbench/notebooks/sanitize.cfg",
                 "workbench/node_tools/package-lock.json", "workbench/mesh/validate_gltf.js"):
        assert name in names, name
    committed = {p.relative_to(PROJECT_ROOT).as_posix() for p in (PROJECT_ROOT / "sample_data").rglob("*")
                 if p.is_file()}
    assert {f"workbench/{name}" for name in committed} <= names


def test_the_installed_package_is_the_wheel(installed):
    code = ("import workbench, workbench.resources as r; print(workbench.__file__); "
            "print(r.sample_clips()); print(r.checkout_root())")
    out = _run([installed["python"], "-c", code], env=installed["env"], cwd=installed["cwd"]).split("\n")
    site = str(installed["site"])
    assert out[0].startswith(site) and out[1].startswith(site), out
    assert out[2] == "None"


def test_help_train_and_exaggerate_a_bundled_clip(installed):
    workbench, env, cwd = installed["bin"] / "workbench", installed["env"], installed["cwd"]
    out = _run([workbench, "--help"], env=env, cwd=cwd)
    assert "train" in out and "exaggerate" in out and "lab" in out
    out = _run([workbench, "train", "-o", "model.json"], env=env, cwd=cwd)
    assert "trained 10 gestures" in out
    model = json.loads((cwd / "model.json").read_text())
    assert model  # a JSON model, loadable below
    clip = _run([installed["python"], "-c", "from workbench.resources import sample_clips; "
                 "print(sample_clips() / 'punch.bvh')"], env=env, cwd=cwd).strip()
    assert clip.startswith(str(installed["site"]))
    out = _run([workbench, "exaggerate", clip, "--group", "right_arm", "--magnitude", "3", "--start", "1",
                "--duration", "1", "-o", "punch-exaggerated.bvh", "--json"], env=env, cwd=cwd)
    summary = json.loads(out)
    assert summary["frames_changed"] > 0
    assert (cwd / "punch-exaggerated.bvh").read_text().startswith("HIERARCHY")


def test_a_tutorial_runs_under_nbval_from_a_copy(installed):
    env, cwd = installed["env"], installed["cwd"]
    bundled = installed["site"] / "workbench" / "notebooks"
    shutil.copy(bundled / TUTORIAL, cwd / TUTORIAL)
    shutil.copy(bundled / "sanitize.cfg", cwd / "sanitize.cfg")
    out = _run([installed["python"], "-m", "pytest", "-p", "no:cacheprovider", "-q", "--nbval",
                "--nbval-sanitize-with", "sanitize.cfg", TUTORIAL], env=env, cwd=cwd, timeout=400)
    assert " passed" in out and "failed" not in out, out


def test_lab_outside_a_checkout_copies_the_tutorials_and_keeps_the_token(installed):
    env, cwd = installed["env"], installed["cwd"]
    served, out = run_lab_and_list([installed["bin"] / "workbench", "lab", "--no-browser"], env=env, cwd=cwd)
    copies = Path(env["XDG_DATA_HOME"]) / "cartoon-motion-workbench" / "notebooks"
    assert {"00_workbench.ipynb", TUTORIAL} <= served
    assert (copies / "00_workbench.ipynb").is_file()
    assert f"The tutorials are in {copies}" in out


def test_an_editable_install_finds_the_top_level_folders(tmp_path):
    """pip install -e: the same function finds the checkout's sample_data/ and notebooks/."""
    env = {key: value for key, value in os.environ.items() if key not in ("PYTHONPATH", "PYTHONHOME")}
    source = _copy_sources(tmp_path / "checkout")
    python, _ = _fresh_venv(tmp_path / "venv", env)
    _run([python, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
          "--ignore-installed", "-q", "-e", source], env=env, cwd=tmp_path)
    code = ("import workbench, workbench.resources as r; print(workbench.__file__); "
            "print(r.sample_data()); print(r.notebooks()); print(r.checkout_root())")
    out = _run([python, "-c", code], env=env, cwd=tmp_path).split("\n")
    assert out[:4] == [str(source / "workbench" / "__init__.py"), str(source / "sample_data"),
                       str(source / "notebooks"), str(source)]
