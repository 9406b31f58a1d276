"""``workbench lab`` opens the tutorials in JupyterLab; ``workbench info`` says
what is installed and where the data is; ``workbench node-tools`` installs the
optional node tools (glTF validator, widget HTML manager) into the user's data
folder.

The lab command keeps JupyterLab's own protection: it listens on localhost with
a token unless the user asks otherwise through JupyterLab's own options, which
are passed through unchanged.

Inside a source checkout it serves the checkout's ``notebooks/``. Installed
from a wheel it serves a copy of the bundled tutorials in the user's data
folder (``workbench.resources.user_data_dir() / "notebooks"``): the package's
own files stay read-only, and the user's edits survive upgrades. A copy the
user changed is never replaced without asking: the bundled version of a
tutorial that changed since it was copied is offered on a terminal, and kept
beside it as ``NAME.new.ipynb`` otherwise.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from workbench import resources
from workbench.storage import atomic_write

DEFAULT_NOTEBOOK = "00_workbench.ipynb"
# What was copied (name -> sha256), to tell the user's edits from an older bundled version.
COPIES_MANIFEST = ".workbench-tutorials.json"


def lab_command(notebooks_dir: Path, extra_args: list[str], open_notebook: bool = True) -> list[str]:
    """The JupyterLab command line for ``workbench lab``.

    ``extra_args`` go to JupyterLab unchanged (``--no-browser``, ``--port``,
    ``--ServerApp.ip`` ...). The server stays on localhost with its token.
    """
    command = [sys.executable, "-m", "jupyterlab", f"--ServerApp.root_dir={notebooks_dir}"]
    if not any(arg.startswith("--ServerApp.ip") or arg.startswith("--ip") for arg in extra_args):
        command.append("--ServerApp.ip=localhost")
    if hasattr(os, "geteuid") and os.geteuid() == 0 and "--allow-root" not in extra_args:
        # Containers and CI machines run as root; JupyterLab refuses without this.
        command.append("--allow-root")
    command.extend(extra_args)
    if open_notebook and (notebooks_dir / DEFAULT_NOTEBOOK).exists():
        command.append(str(notebooks_dir / DEFAULT_NOTEBOOK))
    return command


def default_notebooks_dir() -> Path:
    """The checkout's notebooks/, or the tutorials' copy in the user's data folder."""
    root = resources.checkout_root()
    if root is not None:
        return root / "notebooks"
    return resources.user_data_dir() / "notebooks"


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _ask_replace(name: str) -> bool:
    if not sys.stdin.isatty():
        return False
    answer = input(f"{name}: you changed your copy, and the installed workbench has a newer version.\n"
                   f"Replace your copy with the new one (yours is kept as a .bak file)? [y/N] ")
    return answer.strip().lower() in ("y", "yes")


def copy_tutorials(target: Path, source: Path | None = None, ask=_ask_replace) -> list[str]:
    """Copy the bundled tutorials into ``target``; return one line per change made.

    A tutorial missing in ``target`` is copied. One the user has not changed
    since it was copied is brought up to date. One the user changed is kept:
    when the bundled version differs, ``ask(name)`` decides whether it is
    replaced (the user's file kept as ``NAME.bak.ipynb``); if not, the bundled
    version is put beside it as ``NAME.new.ipynb``.
    """
    source = resources.notebooks() if source is None else Path(source)
    target.mkdir(parents=True, exist_ok=True)
    manifest_path = target / COPIES_MANIFEST
    try:
        copied = json.loads(manifest_path.read_text())
    except (FileNotFoundError, ValueError):
        copied = {}
    changes = []
    for notebook in sorted(source.glob("*.ipynb")):
        name, bundled = notebook.name, _digest(notebook)
        mine = target / name
        if mine.exists():
            current = _digest(mine)
            if current == bundled:
                copied[name] = bundled
                continue
            if current != copied.get(name):  # the user's edits
                beside = mine.with_suffix(".new.ipynb")
                if bundled == copied.get(name) or (beside.exists() and _digest(beside) == bundled):
                    continue  # nothing new to offer
                if not ask(name):
                    shutil.copyfile(notebook, beside)
                    changes.append(f"kept your {name}; the new version is beside it as {beside.name}")
                    continue
                backup = mine.with_suffix(".bak.ipynb")
                shutil.copyfile(mine, backup)
                changes.append(f"replaced {name} (your copy is {backup.name})")
            else:
                changes.append(f"updated {name}")
        else:
            changes.append(f"copied {name}")
        atomic_write(mine, Path(notebook).read_bytes(), what="tutorial")
        copied[name] = bundled
    atomic_write(manifest_path, json.dumps(copied, indent=1, sort_keys=True), what="tutorials manifest")
    return changes


def _run_lab(args) -> int:
    if args.notebooks is not None:
        notebooks_dir = Path(args.notebooks).resolve()
        if not notebooks_dir.is_dir():
            raise FileNotFoundError(f"no notebooks folder at {notebooks_dir}")
    else:
        notebooks_dir = default_notebooks_dir()
        if resources.checkout_root() is None:
            for line in copy_tutorials(notebooks_dir):
                print(f"tutorials: {line}", flush=True)
            print(f"The tutorials are in {notebooks_dir}", flush=True)
    command = lab_command(notebooks_dir, args.jupyter_args)
    print("Starting JupyterLab:", " ".join(command), flush=True)
    if os.name == "posix":
        # Become the server, so that stopping this process stops JupyterLab
        # (a child would be left running when this one is killed).
        sys.stdout.flush()
        os.execv(command[0], command)
    return subprocess.call(command)


def install_node_tools(target: Path | None = None) -> Path:
    """``npm ci`` of the bundled package.json and package-lock.json into ``target``.

    Default ``target``: ``node/`` in the user's data folder, where
    :func:`workbench.resources.node_package` looks. Returns the node_modules folder.
    """
    target = Path(target) if target is not None else resources.user_data_dir() / "node"
    npm = shutil.which("npm")
    if npm is None or shutil.which("node") is None:
        raise FileNotFoundError("the node tools need Node.js and npm, which are not installed "
                                "(Debian: sudo apt-get install nodejs npm; elsewhere: https://nodejs.org)")
    target.mkdir(parents=True, exist_ok=True)
    for path in resources.node_tools_manifest():
        shutil.copyfile(path, target / path.name)
    print(f"Installing the glTF validator and the widget HTML manager into {target} (npm ci)...", flush=True)
    done = subprocess.run([npm, "ci", "--ignore-scripts", "--no-audit", "--no-fund", "--prefix", str(target)],
                          check=False)
    if done.returncode != 0:
        raise OSError(f"npm ci failed in {target} (exit code {done.returncode}): see npm's messages above")
    return target / "node_modules"


def _run_node_tools(args) -> int:
    folder = install_node_tools(args.target)
    print(f"Installed in {folder}: the .glb exports are validated and the HTML page export works.")
    return 0


def _run_info(args) -> int:
    from importlib.metadata import PackageNotFoundError, version

    import workbench

    print(f"workbench {workbench.__version__} at {Path(workbench.__file__).parent}")
    print(f"tutorials:   {resources.notebooks()} (workbench lab serves {default_notebooks_dir()})")
    print(f"sample data: {resources.sample_data()}")
    for name in ("gltf-validator", "@jupyter-widgets/html-manager"):
        found = resources.node_package(name)
        print(f"  {name}: {found or 'not installed (' + resources.node_tools_hint() + ')'}")
    for name in ("numpy", "scipy", "scikit-learn", "jupyterlab", "ipywidgets",
                 "pythreejs", "bqplot", "hidapi"):
        try:
            print(f"  {name} {version(name)}")
        except PackageNotFoundError:
            print(f"  {name} not installed")
    return 0


def register(subparsers) -> None:
    lab = subparsers.add_parser(
        "lab",
        help="open the workbench tutorials in JupyterLab (localhost, token on)",
        description=(
            "Open 00_workbench.ipynb in JupyterLab: the checkout's notebooks/ in a source "
            "checkout, else a copy of the bundled tutorials in your data folder (your edits "
            "are kept). Options it does not know go to JupyterLab unchanged, for example "
            "'workbench lab --no-browser --port 8899' on a remote machine."
        ),
    )
    lab.add_argument("--notebooks", default=None, help="folder to serve as it is (no copying)")
    lab.set_defaults(handler=_run_lab, passthrough=True, jupyter_args=[])

    info = subparsers.add_parser("info", help="versions, and where the tutorials and sample data are")
    info.set_defaults(handler=_run_info)

    tools = subparsers.add_parser(
        "node-tools", help="install the glTF validator and the HTML page's scripts (needs npm)",
        description="npm ci of the pinned node tools into your data folder: the Khronos glTF "
                    "validator (checks .glb exports) and the widget HTML manager (the HTML page export).")
    tools.add_argument("--target", default=None, help="folder to install into (default: your data folder)")
    tools.set_defaults(handler=_run_node_tools)
