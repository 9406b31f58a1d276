"""Checks on a whole test run, as pytest hooks (tests/conftest.py registers them).

`make test` passes --allowed-skips=tests/allowed_skips.txt: a skip whose reason
is not listed there fails the run (the test command must not pass while tests
that need chromium, node or the real data quietly did not run). Every process
the run started is found by a marker in its environment (tests/browser/processes.py);
any still running at the end is stopped, and the run fails.
"""

from __future__ import annotations

import os
import re
import signal
import uuid
from pathlib import Path

import pytest

from browser.processes import RUN_MARKER, stop_marked

ALLOWED_SKIPS = Path(__file__).with_name("allowed_skips.txt")
# What the run saw: its marker, its skips (node id, reason), what was left running.
_RUN = {"marker": None, "skips": [], "left_running": [], "unexpected_skips": []}


def pytest_addoption(parser):
    parser.addoption("--allowed-skips", metavar="FILE", default=None,
                     help="fail the run when a test skips for a reason that FILE does not list")


def read_allowed_skips(path: Path, on_ci: bool) -> list[tuple[str, str]]:
    """(reason prefix, why it may skip) from ``path``; lines marked [not on CI] only off CI."""
    allowed = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if " -- " not in line:
            raise ValueError(f"{path}, line {number}: expected 'REASON -- WHY', got {line!r}")
        reason, why = (part.strip() for part in line.split(" -- ", 1))
        if why.startswith("[not on CI]") and on_ci:
            continue
        allowed.append((reason, why))
    return allowed


def _skip_reason(report) -> str:
    longrepr = report.longrepr
    reason = longrepr[2] if isinstance(longrepr, tuple) else str(longrepr)
    return re.sub(r"^Skipped: ", "", reason)


def pytest_configure(config):
    # Children inherit this; the run's end looks for it (tests/browser/processes.py).
    _RUN.update(marker=os.environ.setdefault(RUN_MARKER, uuid.uuid4().hex), skips=[], left_running=[],
                unexpected_skips=[])
    # SIGTERM (a CI timeout, `kill`) unwinds like Ctrl-C, so fixtures stop their servers.
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, signal.default_int_handler)


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _RUN["skips"].append((report.nodeid, _skip_reason(report)))


def pytest_collectreport(report):
    if report.skipped:
        _RUN["skips"].append((report.nodeid, _skip_reason(report)))


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    """After the session's fixtures are torn down: stop what is left, apply the skip list."""
    config = session.config
    _RUN["left_running"] = stop_marked(_RUN["marker"])
    if _RUN["left_running"] and session.exitstatus == 0:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
    option = config.getoption("--allowed-skips", None)
    if option:
        allowed = read_allowed_skips(Path(option), on_ci=bool(os.environ.get("CI")))
        _RUN["unexpected_skips"] = [(node, reason) for node, reason in _RUN["skips"]
                                    if not any(reason.startswith(prefix) for prefix, _ in allowed)]
        if _RUN["unexpected_skips"] and session.exitstatus == 0:
            session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, config):
    if _RUN["left_running"]:
        terminalreporter.section("processes left running by the run (now stopped)", sep="=", red=True)
        for line in _RUN["left_running"]:
            terminalreporter.line(line)
    unexpected = _RUN["unexpected_skips"]
    if unexpected:
        terminalreporter.section("skips that are not allowed (tests/allowed_skips.txt)", sep="=", red=True)
        for node, reason in unexpected:
            terminalreporter.line(f"{node}: {reason}")
        terminalreporter.line("These tests must run here: install what they need (make browser, "
                              "make node-tools) or list the skip with its reason.")
