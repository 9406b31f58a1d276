"""The processes a test run starts, found by a marker in their environment.

Every process started during a run (JupyterLab servers, their kernels, nbval's
kernels, Chromium and Playwright's driver, ``workbench`` subprocesses) inherits
``WORKBENCH_TEST_RUN=<id of the run>`` from the test process; Linux shows each
process's initial environment in ``/proc/PID/environ``, so the run can list
what is still alive at its end, whoever its parent is now (a server whose
parent died is adopted by init, but keeps its environment). Kernels start in
a session of their own, so stopping a server's process group would miss them;
the marker does not.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

RUN_MARKER = "WORKBENCH_TEST_RUN"
PROC = Path("/proc")


def can_list() -> bool:
    """True where processes can be found by their environment (Linux)."""
    return (PROC / str(os.getpid()) / "environ").exists()


def marked(value: str, name: str = RUN_MARKER) -> list[int]:
    """PIDs of the live processes (not this one) started with ``name=value`` in their environment."""
    needle = f"{name}={value}".encode()
    found = []
    for entry in PROC.iterdir() if can_list() else ():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / "environ").read_bytes()
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if needle in environ.split(b"\0"):
            found.append(int(entry.name))
    return found


def describe(pid: int) -> str:
    """``PID: command line`` (a short one) for messages."""
    try:
        command = (PROC / str(pid) / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        command = "(gone)"
    return f"{pid}: {command.strip()[:160]}"


def _alive(pid: int) -> bool:
    try:
        state = (PROC / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"  # a zombie has ended; its parent only has not reaped it yet


def stop(pids, grace_s: float = 10.0) -> None:
    """SIGTERM each process, then SIGKILL those still running after ``grace_s``."""
    pids = list(pids)
    for pid in pids:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + grace_s
    while time.monotonic() < deadline and any(_alive(pid) for pid in pids):
        time.sleep(0.1)
    for pid in pids:
        if _alive(pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def stop_marked(value: str, name: str = RUN_MARKER, grace_s: float = 10.0) -> list[str]:
    """Stop every live process carrying ``name=value``; return their descriptions."""
    pids = [pid for pid in marked(value, name) if _alive(pid)]
    found = [describe(pid) for pid in pids]
    stop(pids, grace_s)
    return found
