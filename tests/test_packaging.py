"""What the package declares: dependencies that match its imports, environment.yml
in step with pyproject.toml, the node tools pinned by a lockfile, and the
bundled data reachable as package data."""

from __future__ import annotations

import ast
import json
import re
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

import yaml
from packaging.requirements import Requirement

from conftest import PROJECT_ROOT

# conda-forge names that differ from PyPI's.
CONDA_TO_PYPI = {}
# environment.yml entries that are not Python distributions.
CONDA_ONLY = {"python", "pip", "nodejs"}
# Declared distributions that nothing imports by name, and why they are declared.
USED_WITHOUT_IMPORT = {
    "jupyterlab": "the server `workbench lab` starts (python -m jupyterlab)",
    "pytest-timeout": "pytest plugin (--timeout, @pytest.mark.timeout)",
    "nbval": "pytest plugin that runs the notebooks (--nbval)",
    "setuptools": "builds the wheel in tests/test_wheel.py",
    "hidapi": "imported by name at run time (workbench/capture/wiimote.py: hidraw, else hid)",
    "mutmut": "mutation testing, run as a program (make mutation)",
}
# Folders whose imports count (tools/ holds developer scripts, when there).
CODE_FOLDERS = ("workbench", "tests", "benchmarks", "tools")


def _pyproject() -> dict:
    return tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())


def _requirements(specs) -> dict[str, Requirement]:
    return {Requirement(s).name.lower(): Requirement(s) for s in specs}


def _runtime() -> dict[str, Requirement]:
    return _requirements(_pyproject()["project"]["dependencies"])


def _test_extra() -> dict[str, Requirement]:
    return _requirements(_pyproject()["project"]["optional-dependencies"]["test"])


def _conda_requirements() -> dict[str, Requirement]:
    env = yaml.safe_load((PROJECT_ROOT / "environment.yml").read_text())
    entries = []
    for item in env["dependencies"]:
        if isinstance(item, dict):
            entries.extend(item.get("pip", []))
        else:
            entries.append(item)
    requirements = {}
    for entry in entries:
        # conda's "name>=1,<2" and "name 1.2" spellings -> a PEP 508 requirement.
        spec = re.sub(r"^([A-Za-z0-9_.\-]+)\s+(?=[0-9])", r"\1==", entry.strip())
        requirement = Requirement(spec)
        name = CONDA_TO_PYPI.get(requirement.name, requirement.name).lower()
        requirements[name] = requirement
    return requirements


def _imported_distributions(folder: Path) -> dict[str, set[str]]:
    """Distribution name -> the files under ``folder`` that import it (third-party only)."""
    owners = packages_distributions()
    if not folder.is_dir():
        return {}
    local = {p.stem for p in folder.rglob("*.py")} | {p.name for p in folder.rglob("*") if p.is_dir()}
    found: dict[str, set[str]] = {}
    for path in folder.rglob("*.py"):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top in sys.stdlib_module_names or top in local or top in ("workbench", "tests"):
                    continue
                for dist in owners.get(top, [top]):  # not installed: the module's own name
                    found.setdefault(dist.lower(), set()).add(str(path.relative_to(PROJECT_ROOT)))
    return found


def test_environment_yml_matches_pyproject_dependencies_and_test_tools():
    conda = _conda_requirements()
    declared = {**_runtime(), **_test_extra()}
    for name, requirement in declared.items():
        assert name in conda, f"{name} is in pyproject.toml but not in environment.yml"
        assert conda[name].specifier == requirement.specifier, (
            f"{name}: pyproject.toml says {requirement.specifier}, "
            f"environment.yml says {conda[name].specifier}")
    extra = set(conda) - set(declared) - CONDA_ONLY
    assert not extra, f"environment.yml names packages pyproject.toml does not: {sorted(extra)}"


def test_python_bound_agrees():
    conda = _conda_requirements()
    assert str(conda["python"].specifier) == _pyproject()["project"]["requires-python"]


def test_design_card_packages_are_runtime_dependencies():
    assert {"jupyterlab", "ipywidgets", "pythreejs", "numpy", "scipy", "hidapi",
            "scikit-learn"} <= set(_runtime())


def test_test_extra_has_the_oracles_and_runners():
    assert {"pytest", "nbval", "playwright", "hypothesis", "hmmlearn", "dtaidistance",
            "bvhio", "mutmut"} <= set(_test_extra())
    assert _pyproject()["project"]["scripts"]["workbench"] == "workbench.cli:main"


def test_verified_bounds():
    runtime, test = _runtime(), _test_extra()
    assert "2.4.1" not in runtime["pythreejs"].specifier and "2.4.2" in runtime["pythreejs"].specifier
    assert "0.13.1" in runtime["bqplot"].specifier and "0.12.40" not in runtime["bqplot"].specifier
    assert "0.3.2" in test["hmmlearn"].specifier and "0.4.0" not in test["hmmlearn"].specifier


def _optional_features() -> set[str]:
    """Distributions of the extras other than ``test`` (optional features such as a cluster)."""
    extras = _pyproject()["project"]["optional-dependencies"]
    return {name for extra, specs in extras.items() if extra != "test" for name in _requirements(specs)}


def test_every_import_of_the_package_is_a_runtime_dependency():
    runtime = set(_runtime()) | _optional_features()
    test_only = set(_test_extra()) - runtime
    for dist, files in _imported_distributions(PROJECT_ROOT / "workbench").items():
        if dist in test_only:
            # Only the benchmark against hmmlearn may use a test dependency, and it says so.
            assert files == {"workbench/recognition/benchmark.py"}, (dist, files)
            continue
        assert dist in runtime, f"{sorted(files)} import {dist}, which pyproject.toml does not declare"


def test_every_import_of_the_tests_is_declared():
    declared = set(_runtime()) | set(_test_extra()) | _optional_features()
    for folder in CODE_FOLDERS[1:]:
        for dist, files in _imported_distributions(PROJECT_ROOT / folder).items():
            assert dist in declared, f"{sorted(files)} import {dist}, which pyproject.toml does not declare"


def test_every_declared_dependency_is_used():
    imported = set()
    for folder in CODE_FOLDERS:
        imported |= set(_imported_distributions(PROJECT_ROOT / folder))
    declared = {**_runtime(), **_test_extra()}
    unused = {name for name in declared if name not in imported}
    never = sorted(unused - set(USED_WITHOUT_IMPORT))
    assert not never, f"declared but never imported: {never}"
    stale = {name for name in USED_WITHOUT_IMPORT if name in declared and name in imported}
    assert not stale, f"imported after all (drop them from USED_WITHOUT_IMPORT): {sorted(stale)}"


def test_no_importorskip_of_a_declared_dependency():
    declared = set(_runtime()) | set(_test_extra())
    owners = packages_distributions()
    for path in (PROJECT_ROOT / "tests").rglob("*.py"):
        for module in re.findall(r"importorskip\(\s*[\"']([\w.]+)", path.read_text()):
            dists = {d.lower() for d in owners.get(module.split(".")[0], [])}
            assert not dists & declared, f"{path.name} skips when {module} is missing, but it is declared"


def test_node_tools_are_pinned_by_the_lockfile():
    package = json.loads((PROJECT_ROOT / "package.json").read_text())
    lock = json.loads((PROJECT_ROOT / "package-lock.json").read_text())
    assert package["private"] is True
    assert set(package["dependencies"]) == {"gltf-validator", "@jupyter-widgets/html-manager"}
    assert lock["packages"][""]["dependencies"] == package["dependencies"], (
        "package-lock.json is out of date: run npm install --package-lock-only")
    for name, version in package["dependencies"].items():
        assert re.fullmatch(r"\d+\.\d+\.\d+(-[\w.]+)?", version), f"{name}: pin an exact version"
        assert lock["packages"][f"node_modules/{name}"]["version"] == version
    install = (PROJECT_ROOT / ".ci" / "install-node-tools.sh").read_text()
    assert "npm ci" in install and "npm install " not in install


def test_bundled_folders_are_package_data():
    """The links in workbench/ point at the top-level folders, and the wheel takes what they hold."""
    for name, target in (("sample_data", "../sample_data"), ("notebooks", "../notebooks"),
                         ("node_tools/package.json", "../../package.json"),
                         ("node_tools/package-lock.json", "../../package-lock.json")):
        link = PROJECT_ROOT / "workbench" / name
        assert link.is_symlink() and str(link.readlink()) == target, name
    globs = _pyproject()["tool"]["setuptools"]["package-data"]["workbench"]
    assert {"sample_data/**/*", "notebooks/*.ipynb", "node_tools/package.json",
            "node_tools/package-lock.json"} <= set(globs)
