"""Fixtures for the browser tests: one real JupyterLab server and one headless
Chromium for the whole session (see server.py). Without Debian's chromium or
the playwright package every browser test skips and says how to get them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from .server import ARTIFACTS, NOTEBOOKS, LabServer, chromium_missing, launch_chromium, recorded_page, start_lab

__all__ = ["NOTEBOOKS", "LabServer"]


@pytest.fixture(scope="session")
def browser_available() -> None:
    reason = chromium_missing()
    if reason:
        pytest.skip(reason)


# The lab of this session, once a test has asked for it.
_RUNNING_LABS: list[LabServer] = []


@pytest.fixture(scope="session")
def lab_server(tmp_path_factory, browser_available) -> LabServer:
    with start_lab(tmp_path_factory.mktemp("lab")) as server:
        _RUNNING_LABS.append(server)
        try:
            yield server
        finally:
            _RUNNING_LABS.remove(server)


def _stop_kernels() -> None:
    for server in _RUNNING_LABS:
        server.stop_kernels()


@pytest.fixture(scope="module", autouse=True)
def _kernels_stopped_after_each_module():
    """Each module's kernels are shut down when the module ends (after its own
    module fixtures have closed their pages)."""
    yield
    _stop_kernels()


@pytest.fixture(scope="session")
def browser(browser_available):
    with launch_chromium() as instance:
        yield instance


@pytest.fixture
def lab_page(browser):
    """A fresh browser page (1280x900) whose console is recorded; closed afterwards, and the
    kernels of its notebooks shut down."""
    with recorded_page(browser) as page:
        yield page
    _stop_kernels()  # its notebook's kernel too


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
