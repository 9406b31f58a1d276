"""How long each tutorial takes to run top to bottom on the bundled data.

Runs every notebook in notebooks/ (or the ones named) in a fresh kernel with
nbclient, as "Run All" would, with recordings going to a temporary folder, and
prints the seconds per notebook: the whole run (kernel start included) and the
cells alone (the sum of each cell's own execution time, as the kernel reports
it). The target is 30 s of cells per tutorial. The browser tests run the same
notebooks in JupyterLab and write their times to
test-artifacts/browser/notebook_seconds.json; those include the browser's
drawing and depend on the machine's load, so they are read, not asserted.

Run:  .venv/bin/python benchmarks/notebook_times.py [NOTEBOOK ...] [--json]
Exits 1 when a notebook's cells miss the target.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import nbformat
from nbclient import NotebookClient

PROJECT_ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = PROJECT_ROOT / "notebooks"
TARGET_S = 30.0


def cell_seconds(cell) -> float:
    """A cell's own execution time, from the timing nbclient stores (ISO times)."""
    timing = cell.get("metadata", {}).get("execution", {})
    start, end = timing.get("iopub.execute_input"), timing.get("shell.execute_reply")
    if not start or not end:
        return 0.0
    parse = lambda text: datetime.fromisoformat(text.replace("Z", "+00:00"))  # noqa: E731
    return (parse(end) - parse(start)).total_seconds()


def run_notebook(path: Path) -> dict:
    notebook = nbformat.read(path, as_version=4)
    began = time.perf_counter()
    NotebookClient(notebook, timeout=600, kernel_name="python3", record_timing=True,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    whole = time.perf_counter() - began
    cells = sorted(((cell_seconds(cell), index) for index, cell in enumerate(notebook.cells)
                    if cell.cell_type == "code"), reverse=True)
    return {"notebook": path.name, "whole_s": round(whole, 2),
            "cells_s": round(sum(seconds for seconds, _ in cells), 2),
            "slowest_cells": [{"cell": index, "s": round(seconds, 2)} for seconds, index in cells[:3]]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebooks", nargs="*", help="notebook file names (default: all)")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    args = parser.parse_args(argv)
    paths = ([NOTEBOOKS / name for name in args.notebooks] if args.notebooks
             else sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")))
    results = []
    with tempfile.TemporaryDirectory() as recordings:
        os.environ["WORKBENCH_RECORDINGS"] = recordings
        for path in paths:
            result = run_notebook(path)
            results.append(result)
            if not args.json:
                slowest = ", ".join(f"cell {c['cell']} {c['s']:.1f} s" for c in result["slowest_cells"])
                print(f"{result['notebook']:32s} cells {result['cells_s']:5.1f} s   whole "
                      f"{result['whole_s']:5.1f} s   (slowest: {slowest})", flush=True)
    load = os.getloadavg()[0]
    missed = [r["notebook"] for r in results if r["cells_s"] > TARGET_S]
    if args.json:
        print(json.dumps({"target_s": TARGET_S, "load_average": load, "notebooks": results}, indent=1))
    else:
        print(f"target: cells under {TARGET_S:.0f} s per notebook; load average {load:.1f}; "
              + (f"missed: {', '.join(missed)}" if missed else "all under the target"))
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
