"""Shared test fixtures: where the project and the real data are."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.resources import sample_data

PROJECT_ROOT = Path(__file__).resolve().parent.parent
SAMPLE_DATA = sample_data()  # the bundled data, as the package finds it
# Real data nobody here made, beside the project (never copied into it).
SHARED_DATA = PROJECT_ROOT.parent / "shared" / "data"
UCR_WIIMOTE = SHARED_DATA / "gestures" / "wiimote-ucr"
BVH_DIR = SHARED_DATA / "bvh"


def require_shared(path: Path) -> Path:
    """Skip the calling test with a clear reason when the real data is absent."""
    if not path.exists():
        pytest.skip(f"real data not found at {path} (../shared/data beside the project)")
    return path


def real_bvh_clips() -> list[Path]:
    """Every real BVH clip in ../shared/data/bvh (empty when it is absent)."""
    return sorted(BVH_DIR.rglob("*.bvh")) if BVH_DIR.exists() else []


@pytest.fixture
def ucr_wiimote_dir() -> Path:
    return require_shared(UCR_WIIMOTE)


@pytest.fixture
def bvh_dir() -> Path:
    return require_shared(BVH_DIR)



# The run's checks (allowed skips, processes left running): hooks in run_checks.py.
from run_checks import (  # noqa: E402,F401
    pytest_addoption, pytest_collectreport, pytest_configure, pytest_runtest_logreport,
    pytest_sessionfinish, pytest_terminal_summary)
