"""Shared test fixtures: where the project and the real data are."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# Property tests: a modest budget on a developer's machine, a larger one on CI
# (CI=true), random every run (no derandomize: each run tries new examples, and
# a failure prints the example and its seed to reproduce it).
settings.register_profile("dev", max_examples=40, deadline=None)
settings.register_profile("ci", max_examples=150, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE")
                      or ("ci" if os.environ.get("CI", "").lower() == "true" else "dev"))

PROJECT_ROOT = Path(__file__).resolve().parent.parent
SAMPLE_DATA = PROJECT_ROOT / "sample_data"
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
