"""The run's own checks, each tried on a small pytest run of its own: a skip not
on the allowed list fails the run, and a JupyterLab server with a kernel is
stopped, whole, when its test fails or the run is interrupted."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
import uuid
from pathlib import Path

import pytest

from browser.processes import RUN_MARKER, can_list, describe, marked
from conftest import PROJECT_ROOT
from run_checks import ALLOWED_SKIPS, read_allowed_skips

TESTS = PROJECT_ROOT / "tests"


def _sub_run(tmp_path, source: str, *args, marker: str | None = None, env=None) -> subprocess.Popen:
    """Start ``python -m pytest`` on one test file written in ``tmp_path``, with the run checks."""
    (tmp_path / "test_sub.py").write_text(textwrap.dedent(source))
    run_env = dict(os.environ, **(env or {}))
    run_env["PYTHONPATH"] = os.pathsep.join([str(TESTS), str(PROJECT_ROOT)])
    run_env[RUN_MARKER] = marker or uuid.uuid4().hex
    run_env.pop("CI", None)
    command = [sys.executable, "-m", "pytest", "-p", "run_checks", "-p", "no:cacheprovider", "-q", "-rs",
               f"--rootdir={tmp_path}", str(tmp_path / "test_sub.py"), *args]
    return subprocess.Popen(command, cwd=tmp_path, env=run_env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


SKIPPING = """
    import pytest

    def test_needs_chromium():
        pytest.skip("chromium is missing")

    def test_needs_real_data():
        pytest.skip("real data not found at /nowhere")

    def test_runs():
        assert True
"""


def test_a_skip_not_on_the_list_fails_the_run(tmp_path):
    allowed = tmp_path / "allowed.txt"
    allowed.write_text("# comment\nreal data not found at -- outside the project\n")
    run = _sub_run(tmp_path, SKIPPING, f"--allowed-skips={allowed}")
    out, _ = run.communicate(timeout=120)
    assert run.returncode == 1, out
    assert "skips that are not allowed" in out
    assert "test_sub.py::test_needs_chromium: chromium is missing" in out
    assert "test_needs_real_data" not in out.split("skips that are not allowed")[1]
    assert "SKIPPED [1] test_sub.py:5: chromium is missing" in out  # said in the summary (-rs)


def test_listed_skips_pass_and_without_the_option_nothing_changes(tmp_path):
    allowed = tmp_path / "allowed.txt"
    allowed.write_text("real data not found at -- outside\nchromium is missing -- a test of the list\n")
    run = _sub_run(tmp_path, SKIPPING, f"--allowed-skips={allowed}")
    out, _ = run.communicate(timeout=120)
    assert run.returncode == 0, out
    run = _sub_run(tmp_path, SKIPPING)
    out, _ = run.communicate(timeout=120)
    assert run.returncode == 0 and "2 skipped" in out, out


def test_the_allowed_list_is_stricter_on_ci(tmp_path):
    here = read_allowed_skips(ALLOWED_SKIPS, on_ci=False)
    on_ci = read_allowed_skips(ALLOWED_SKIPS, on_ci=True)
    assert any(reason.startswith("real data not found") for reason, _ in here)
    assert not any(reason.startswith("real data not found") for reason, _ in on_ci)
    assert all(why for _, why in here)
    bad = tmp_path / "bad.txt"
    bad.write_text("no separator here\n")
    with pytest.raises(ValueError, match="bad.txt, line 1"):
        read_allowed_skips(bad, on_ci=False)


# --------------------------------------------------------------- processes

LAB_TEST = """
    import json, os, time, urllib.request
    from pathlib import Path

    from browser.server import start_lab

    def test_lab(tmp_path):
        with start_lab(tmp_path, artifacts=tmp_path / "artifacts") as server:
            request = urllib.request.Request(server.url + "/api/kernels", data=b"{}", method="POST",
                                             headers={"Content-Type": "application/json"})
            with urllib.request.urlopen(request, timeout=60) as reply:
                kernel = json.load(reply)
            Path(os.environ["READY_FILE"]).write_text("ready")
            deadline = time.monotonic() + 200  # until the outer test has seen the kernel's process
            while not Path(os.environ["SEEN_FILE"]).exists() and time.monotonic() < deadline:
                time.sleep(0.2)
            if os.environ["MODE"] == "fail":
                assert False, "a failing test"
            time.sleep(300)  # until the run is interrupted
"""


@pytest.mark.slow
@pytest.mark.timeout(400)
@pytest.mark.parametrize("mode", ["fail", "terminate"])  # SIGINT takes the same path as SIGTERM
def test_lab_server_and_kernel_are_stopped(tmp_path, mode):
    """However the run ends, nothing it started is left: no server, no kernel."""
    if not can_list():
        pytest.skip("listing a run's processes needs Linux's /proc")
    marker = uuid.uuid4().hex
    ready, seen = tmp_path / "ready", tmp_path / "seen"
    run = _sub_run(tmp_path, LAB_TEST, marker=marker,
                   env={"READY_FILE": str(ready), "SEEN_FILE": str(seen), "MODE": mode})
    try:
        deadline = time.monotonic() + 240
        while not ready.exists():
            assert run.poll() is None, run.communicate()[0]
            assert time.monotonic() < deadline, "the lab did not start a kernel in 240 s"
            time.sleep(0.2)
        # The kernel's process is spawned when its POST returns; a fresh venv may take a while
        # to show it (its state stays "starting" until a client connects, so it is not waited on).
        deadline = time.monotonic() + 120
        while True:
            started = [describe(pid) for pid in marked(marker)]
            if any("ipykernel" in line for line in started) or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        assert any("jupyterlab" in line for line in started), started
        assert any("ipykernel" in line for line in started), started
        seen.write_text("seen")
        if mode == "terminate":  # as a CI timeout or `kill` does; Ctrl-C (SIGINT) unwinds the same way
            run.send_signal(signal.SIGTERM)
        out, _ = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    left = [describe(pid) for pid in marked(marker)]
    assert left == [], f"still running after the run ended:\n" + "\n".join(left)
    assert run.returncode != 0
    # The lab's own teardown stopped them, not the run's last safety net.
    assert "processes left running" not in out, out
