"""``workbench lab`` opens the notebooks in JupyterLab; ``workbench info`` says
what is installed and where the data is.

The lab command keeps JupyterLab's own protection: it listens on localhost with
a token unless the user asks otherwise through JupyterLab's own options, which
are passed through unchanged.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS_DIR = PROJECT_ROOT / "notebooks"
SAMPLE_DATA_DIR = PROJECT_ROOT / "sample_data"
DEFAULT_NOTEBOOK = "00_workbench.ipynb"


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


def _run_lab(args) -> int:
    notebooks_dir = Path(args.notebooks).resolve()
    if not notebooks_dir.is_dir():
        raise FileNotFoundError(f"no notebooks folder at {notebooks_dir}")
    command = lab_command(notebooks_dir, args.jupyter_args)
    env = dict(os.environ)
    env.setdefault("WORKBENCH_SAMPLE_DATA", str(SAMPLE_DATA_DIR))
    print("Starting JupyterLab:", " ".join(command), flush=True)
    return subprocess.call(command, env=env)


def _run_info(args) -> int:
    from importlib.metadata import PackageNotFoundError, version

    import workbench

    print(f"workbench {workbench.__version__} at {Path(workbench.__file__).parent}")
    print(f"notebooks:   {NOTEBOOKS_DIR}")
    print(f"sample data: {SAMPLE_DATA_DIR}")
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
        help="open the workbench notebooks in JupyterLab (localhost, token on)",
        description=(
            "Open notebooks/00_workbench.ipynb in JupyterLab. Options it does not know go "
            "to JupyterLab unchanged, for example "
            "'workbench lab --no-browser --port 8899' on a remote machine."
        ),
    )
    lab.add_argument("--notebooks", default=str(NOTEBOOKS_DIR), help="folder to serve")
    lab.set_defaults(handler=_run_lab, passthrough=True, jupyter_args=[])

    info = subparsers.add_parser("info", help="versions, and where the notebooks and sample data are")
    info.set_defaults(handler=_run_info)

