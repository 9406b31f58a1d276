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


def run_lab_and_list(command, *, env, cwd, timeout_s: float = 180.0) -> tuple[set[str], str]:
    """Start ``command`` (a ``workbench lab`` with ``--no-browser``) on a free port with a token;
    return the names it serves and its output, once it checked that the token is required.

    The server is stopped before this returns.
    """
    import json
    import socket
    import subprocess
    import time
    import urllib.error
    import urllib.request

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    token = "workbench-test-token"
    server = subprocess.Popen([*map(str, command), f"--port={port}", f"--IdentityProvider.token={token}"],
                              env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        listing, deadline = None, time.monotonic() + timeout_s
        while listing is None:
            if server.poll() is not None:
                pytest.fail("JupyterLab exited: " + server.communicate()[0][-3000:])
            assert time.monotonic() < deadline, f"JupyterLab did not answer on localhost in {timeout_s} s"
            try:
                with urllib.request.urlopen(f"http://localhost:{port}/api/contents?token={token}",
                                            timeout=5) as reply:
                    listing = json.load(reply)
            except OSError:
                time.sleep(0.5)
        # The token is on: without it the API refuses.
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"http://localhost:{port}/api/contents", timeout=5)
        assert refused.value.code == 403
    finally:
        server.terminate()
        try:
            out = server.communicate(timeout=30)[0]
        except subprocess.TimeoutExpired:
            server.kill()
            out = server.communicate()[0]
    return {item["name"] for item in listing["content"]}, out



# The run's checks (allowed skips, processes left running): hooks in run_checks.py.
from run_checks import (  # noqa: E402,F401
    pytest_addoption, pytest_collectreport, pytest_configure, pytest_runtest_logreport,
    pytest_sessionfinish, pytest_terminal_summary)
