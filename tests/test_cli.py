"""The console script and ``python -m workbench``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from workbench.cli import COMMAND_MODULES, build_parser, main


def _subcommands() -> set[str]:
    parser = build_parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return set(action.choices)


def test_help_lists_every_registered_subcommand(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for name in _subcommands():
        assert name in out
    assert {"lab", "info"} <= _subcommands()


def test_python_dash_m_matches_console_script():
    by_module = subprocess.run([sys.executable, "-m", "workbench", "--help"],
                               capture_output=True, text=True, check=True).stdout
    script = Path(sys.executable).with_name("workbench")
    if not script.exists():
        pytest.skip(f"console script not installed beside {sys.executable}")
    by_script = subprocess.run([str(script), "--help"], capture_output=True, text=True,
                               check=True).stdout
    assert by_module.replace("__main__.py", "workbench") == by_script
    assert "commands:" in by_script


def test_unknown_option_is_an_error_outside_lab(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["info", "--bogus"])
    assert exit_info.value.code == 2
    assert "--bogus" in capsys.readouterr().err


def test_lab_passes_unknown_options_to_jupyterlab_and_keeps_localhost():
    from workbench.labserver import lab_command

    parser = build_parser()
    args, unknown = parser.parse_known_args(["lab", "--no-browser", "--port", "8899"])
    assert args.passthrough and unknown == ["--no-browser", "--port", "8899"]
    command = lab_command(Path("/tmp"), unknown, open_notebook=False)
    assert "--ServerApp.ip=localhost" in command
    assert not any("token=" in part for part in command), "the lab command must keep the token"


def test_every_command_module_registers():
    import importlib

    for name in COMMAND_MODULES:
        assert callable(importlib.import_module(name).register), name


@pytest.mark.timeout(120)
def test_lab_command_serves_the_notebooks(tmp_path):
    """``workbench lab`` starts a server on localhost that lists the notebooks."""
    import json
    import socket
    import time
    import urllib.request

    from conftest import PROJECT_ROOT

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    token = "workbench-test-token"
    env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTER_CONFIG_DIR=str(tmp_path / "config"), JUPYTER_DATA_DIR=str(tmp_path / "data"))
    env["JUPYTER_PATH"] = os.pathsep.join(p for p in (str(Path(sys.prefix) / "share" / "jupyter"),) if p)
    server = subprocess.Popen(
        [sys.executable, "-m", "workbench", "lab", "--no-browser", f"--port={port}",
         f"--IdentityProvider.token={token}"],
        cwd=PROJECT_ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90
        listing = None
        while time.monotonic() < deadline and listing is None:
            if server.poll() is not None:
                pytest.fail("JupyterLab exited: " + server.stderr.read().decode()[-2000:])
            try:
                with urllib.request.urlopen(
                        f"http://localhost:{port}/api/contents?token={token}", timeout=5) as reply:
                    listing = json.load(reply)
            except OSError:
                time.sleep(0.5)
        assert listing is not None, "JupyterLab did not answer on localhost"
        names = {item["name"] for item in listing["content"]}
        assert "00_workbench.ipynb" in names
        # The token is on: without it the API refuses.
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"http://localhost:{port}/api/contents", timeout=5)
        assert refused.value.code == 403
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()


# ---------------------------------------------------------------------------
# Hostile arguments: each a one-line error, never a traceback


def _run_main(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _replay_file(tmp_path):
    from workbench.capture.io import save_recording
    from workbench.capture.simulated import simulate_gesture

    return save_recording(simulate_gesture("circle", seed=1), tmp_path / "circle.csv")


def test_record_refuses_bad_labels_and_outputs_before_capturing(tmp_path, capsys):
    source = str(_replay_file(tmp_path))
    out = tmp_path / "out"
    for label in ("", "../../x", "/abs", "x" * 5000):
        code, _, err = _run_main(capsys, ["record", "--source", "replay", source, "--label", label,
                                          "-o", str(out / "a.csv")])
        assert code == 1 and err.count("\n") == 1 and "label" in err, err
    assert not out.exists() and not (tmp_path.parent / "x").exists()
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for target in (fifo, "/dev/null", tmp_path):
        # A live remote would be opened next: the output is refused first, so no
        # remote is needed for this error.
        code, _, err = _run_main(capsys, ["record", "--source", "wiimote", "-o", str(target)])
        assert code == 1 and ("not a regular file" in err or "directory" in err), err
    assert os.path.exists("/dev/null") and not Path("/dev/null").is_file()


def test_record_overwrites_only_with_force_and_keeps_the_umask_mode(tmp_path, capsys):
    import stat

    source = str(_replay_file(tmp_path))
    target = tmp_path / ("n" * 245 + ".csv")  # a 249-character name works
    old = os.umask(0o022)
    try:
        assert main(["record", "--source", "replay", source, "-o", str(target)]) == 0
        assert stat.S_IMODE(target.stat().st_mode) == 0o644
        before = target.read_bytes()
        code, _, err = _run_main(capsys, ["record", "--source", "replay", source, "--label", "other",
                                          "-o", str(target)])
        assert code == 1 and "--force" in err and target.read_bytes() == before
        assert main(["record", "--source", "replay", source, "--label", "other", "-o", str(target),
                     "--force"]) == 0
        assert b'"label": "other"' in target.read_bytes()
        assert stat.S_IMODE(target.stat().st_mode) == 0o644
    finally:
        os.umask(old)


def test_exaggerate_with_overflowing_window_or_magnitude(tmp_path, capsys):
    from conftest import SAMPLE_DATA

    clip = str(SAMPLE_DATA / "clips" / "walk.bvh")
    out = str(tmp_path / "out.bvh")
    for extra in (["--magnitude", "3", "--start", "1e308", "--duration", "1e308"],
                  ["--magnitude", "3", "--start", "0", "--duration", "1e308"],
                  ["--magnitude", "1e308", "--start", "0", "--duration", "1"],
                  ["--magnitude", "1e308", "--start", "0", "--duration", "1", "--method", "caf"]):
        code, stdout, err = _run_main(capsys, ["exaggerate", clip, "--group", "right_arm", *extra,
                                               "-o", out, "--json"])
        assert "Infinity" not in stdout and "Traceback" not in err
        if code == 0:  # a window reaching past the clip is clipped to it
            assert json.loads(stdout)["frames_changed"] >= 0
        else:
            assert code == 1 and "error:" in err


def test_ctrl_c_during_start_up_gives_no_traceback(tmp_path):
    import signal
    import time

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    # "ready" once the interpreter itself is up (an interrupt inside Python's own
    # start-up, before any of our code, is not ours to handle); then `python -m
    # workbench` as usual, interrupted while it imports, parses and starts.
    starter = ("import sys, runpy, workbench; sys.stderr.write('ready\\n'); sys.stderr.flush(); "
               "sys.argv = ['workbench'] + sys.argv[1:]; "
               "runpy.run_module('workbench', run_name='__main__', alter_sys=True)")
    for delay in (0.1, 0.3, 0.6):
        process = subprocess.Popen(
            [sys.executable, "-c", starter, "record", "--source", "simulated", "circle",
             "--realtime", "-o", str(tmp_path / f"c{delay}.csv")],
            stderr=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        assert process.stderr.readline() == b"ready\n"
        time.sleep(delay)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
        assert b"Traceback" not in err, err.decode()[-2000:]
        assert process.returncode == 130, (process.returncode, err.decode()[-2000:])
        assert not (tmp_path / f"c{delay}.csv").exists()


def test_record_without_output_goes_to_the_apps_recordings_folder(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "recordings"
    monkeypatch.setenv("WORKBENCH_RECORDINGS", str(folder))
    source = str(_replay_file(tmp_path))
    assert main(["record", "--source", "replay", source, "--label", "wave"]) == 0
    assert main(["record", "--source", "replay", source, "--label", "wave"]) == 0
    saved = sorted(folder.glob("wave-*.csv"))
    assert len(saved) == 2 and all(p.parent == folder.resolve() for p in saved)
    assert main(["record", "--source", "simulated", "push"]) == 0  # the gesture names it
    assert len(list(folder.glob("push-*.csv"))) == 1
    from workbench.capture.io import load_vocabulary

    assert sorted(load_vocabulary(folder)) == ["push", "wave"]  # what the app reloads
    capsys.readouterr()
