"""The set-up scripts of `make test` stop with an error when they cannot
install what the tests need (never a quiet success that turns into skips).
Each runs on a copy in a temporary folder, with stand-ins for id, npm and node."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from conftest import PROJECT_ROOT


def _stand_in(folder: Path, name: str, script: str) -> None:
    path = folder / name
    path.write_text("#!/bin/sh\n" + script + "\n")
    path.chmod(0o755)


def _copy(tmp_path: Path, *names: str) -> Path:
    (tmp_path / ".ci").mkdir()
    for name in names:
        shutil.copy(PROJECT_ROOT / name, tmp_path / name)
    (tmp_path / "bin").mkdir()
    return tmp_path


def _run(script: Path, tmp_path: Path, **env) -> subprocess.CompletedProcess:
    path = f"{tmp_path / 'bin'}{os.pathsep}/usr/bin{os.pathsep}/bin"
    return subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=60,
                          env={"PATH": path, "HOME": str(tmp_path), **env}, check=False)


def test_chromium_script_fails_when_it_cannot_install(tmp_path):
    root = _copy(tmp_path, ".ci/install-chromium.sh")
    _stand_in(root / "bin", "id", "echo 1000")  # not root
    done = _run(root / ".ci/install-chromium.sh", root, WORKBENCH_CHROMIUM=str(tmp_path / "no-chromium"))
    assert done.returncode == 1
    assert "is missing and this is not root" in done.stderr and "apt-get install chromium" in done.stderr


def test_chromium_script_succeeds_when_chromium_is_there(tmp_path):
    root = _copy(tmp_path, ".ci/install-chromium.sh")
    _stand_in(root / "bin", "chromium", "exit 0")
    done = _run(root / ".ci/install-chromium.sh", root, WORKBENCH_CHROMIUM=str(root / "bin" / "chromium"))
    assert done.returncode == 0, done.stderr


def test_node_tools_script_fails_when_npm_ci_fails(tmp_path):
    root = _copy(tmp_path, ".ci/install-node-tools.sh", "package.json", "package-lock.json")
    _stand_in(root / "bin", "node", "exit 0")
    _stand_in(root / "bin", "npm", "echo 'npm ERR! network' >&2; exit 1")
    done = _run(root / ".ci/install-node-tools.sh", root)
    assert done.returncode == 1
    assert "npm ci failed" in done.stderr


def test_node_tools_script_checks_what_npm_installed(tmp_path):
    root = _copy(tmp_path, ".ci/install-node-tools.sh", "package.json", "package-lock.json")
    _stand_in(root / "bin", "node", "exit 0")
    _stand_in(root / "bin", "npm", f'echo "$@" > {tmp_path}/npm-args; exit 0')  # installs nothing
    done = _run(root / ".ci/install-node-tools.sh", root)
    assert done.returncode == 1 and "is missing" in done.stderr
    args = (tmp_path / "npm-args").read_text().split()
    assert args[0] == "ci" and args[args.index("--prefix") + 1] == str(root / ".node")
    assert (root / ".node" / "package-lock.json").read_bytes() == (root / "package-lock.json").read_bytes()


def test_node_tools_script_without_npm_and_not_root_says_what_to_install(tmp_path):
    root = _copy(tmp_path, ".ci/install-node-tools.sh", "package.json", "package-lock.json")
    _stand_in(root / "bin", "id", "echo 1000")
    bare = tmp_path / "bare"  # a PATH with bash's basics but no node or npm
    bare.mkdir()
    for tool in ("dirname", "cmp", "mkdir", "cp", "cat"):
        found = shutil.which(tool)
        if found:
            (bare / tool).symlink_to(found)
    done = subprocess.run(["/bin/bash", str(root / ".ci/install-node-tools.sh")], capture_output=True,
                          text=True, timeout=60, env={"PATH": f"{root / 'bin'}{os.pathsep}{bare}"}, check=False)
    assert done.returncode == 1
    assert "node and npm are needed" in done.stderr and "apt-get install nodejs npm" in done.stderr
