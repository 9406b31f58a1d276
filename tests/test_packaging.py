"""environment.yml and pyproject.toml name the same dependencies with the same bounds."""

from __future__ import annotations

import re
import tomllib

import yaml
from packaging.requirements import Requirement

from conftest import PROJECT_ROOT

# conda-forge names that differ from PyPI's.
CONDA_TO_PYPI = {}


def _pyproject() -> dict:
    return tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())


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


def test_environment_yml_matches_pyproject_dependencies():
    conda = _conda_requirements()
    for spec in _pyproject()["project"]["dependencies"]:
        requirement = Requirement(spec)
        name = requirement.name.lower()
        assert name in conda, f"{name} is in pyproject.toml but not in environment.yml"
        assert conda[name].specifier == requirement.specifier, (
            f"{name}: pyproject.toml says {requirement.specifier}, "
            f"environment.yml says {conda[name].specifier}")
    runtime = {Requirement(s).name.lower() for s in _pyproject()["project"]["dependencies"]}
    extra = set(conda) - runtime - {"python", "pip"}
    assert not extra, f"environment.yml names packages pyproject.toml does not: {sorted(extra)}"


def test_python_bound_agrees():
    conda = _conda_requirements()
    assert str(conda["python"].specifier) == _pyproject()["project"]["requires-python"]


def test_design_card_packages_are_runtime_dependencies():
    names = {Requirement(s).name.lower() for s in _pyproject()["project"]["dependencies"]}
    assert {"jupyterlab", "ipywidgets", "pythreejs", "numpy", "scipy", "hidapi",
            "scikit-learn"} <= names


def test_test_extra_has_the_oracles_and_runners():
    extra = {Requirement(s).name.lower() for s in _pyproject()["project"]["optional-dependencies"]["test"]}
    assert {"pytest", "nbval", "playwright", "hypothesis", "hmmlearn", "bvhio", "mutmut"} <= extra
    assert _pyproject()["project"]["scripts"]["workbench"] == "workbench.cli:main"
