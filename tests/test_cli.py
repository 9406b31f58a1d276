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
    """``workbench lab`` starts a server on localhost, with its token, that lists the notebooks."""
    from conftest import PROJECT_ROOT, run_lab_and_list

    env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTER_CONFIG_DIR=str(tmp_path / "config"), JUPYTER_DATA_DIR=str(tmp_path / "data"))
    env["JUPYTER_PATH"] = str(Path(sys.prefix) / "share" / "jupyter")
    names, _ = run_lab_and_list([sys.executable, "-m", "workbench", "lab", "--no-browser"],
                                env=env, cwd=PROJECT_ROOT, timeout_s=90)
    assert "00_workbench.ipynb" in names
