"""Run notebook 00 and store it with its widget state, small.

    python tools/store_app_notebook.py [NOTEBOOK]     # default notebooks/00_workbench.ipynb

The notebook is run top to bottom by nbclient, which keeps the state of every
widget the kernel made (``store_widget_state``), so the stored notebook opens
in JupyterLab showing the app's first step without running anything; its
markdown keeps the still picture of the app (an attachment) for viewers that
cannot draw widgets. The app's other steps draw their views only once shown,
so their 3D scenes are stored empty (a click on a step needs the kernel
anyway). Each stored Layout lists only the properties set: the widget
manager starts every Layout property at null, so the nulls need not be stored
(that alone is most of the state's size).

Recordings made while it runs go to a temporary folder, never to the user's.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parent.parent
STATE_KEY = "application/vnd.jupyter.widget-state+json"


def compact_state(state: dict) -> int:
    """Drop the null properties of every LayoutModel in a widget state (in place);
    returns how many properties were dropped."""
    dropped = 0
    for model in state["state"].values():
        if model.get("model_name") != "LayoutModel":
            continue
        values = model["state"]
        for key in [key for key, value in values.items() if value is None]:
            del values[key]
            dropped += 1
    return dropped


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0] if argv else ROOT / "notebooks" / "00_workbench.ipynb").resolve()
    notebook = nbformat.read(path, as_version=4)
    with tempfile.TemporaryDirectory() as recordings:
        os.environ["WORKBENCH_RECORDINGS"] = recordings
        NotebookClient(notebook, timeout=600, kernel_name="python3", store_widget_state=True,
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    state = notebook.metadata["widgets"][STATE_KEY]
    before = len(json.dumps(state))
    dropped = compact_state(state)
    nbformat.write(notebook, path)
    print(f"{path.name}: {len(state['state'])} widgets, state {before / 1e6:.2f} MB -> "
          f"{len(json.dumps(state)) / 1e6:.2f} MB ({dropped} null layout properties dropped); "
          f"file {path.stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
