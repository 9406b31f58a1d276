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


@pytest.fixture(scope="session")
def lab_server(tmp_path_factory, browser_available) -> LabServer:
    with start_lab(tmp_path_factory.mktemp("lab")) as server:
        yield server


@pytest.fixture(scope="session")
def browser(browser_available):
    with launch_chromium() as instance:
        yield instance


@pytest.fixture
def lab_page(browser):
    """A fresh browser page (1280x900) whose console is recorded; closed afterwards."""
    with recorded_page(browser) as page:
        yield page


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
