"""UCR Wii Remote protocols run piece by piece, one JSON line per piece, so
that a long run on a loaded machine leaves every finished piece behind.

    python benchmarks/ucr_runs.py OUT.jsonl --protocol B --axes X,Y,Z --rows 0,10,20 [--recipe default]
    python benchmarks/ucr_runs.py OUT.jsonl --protocol A --axes X [--dtw resampled-64-band-0.1]
    python benchmarks/ucr_runs.py --table OUT.jsonl

Protocol B: the given TRAIN row of every class (the r-th row of each class)
trains, the 700 TEST rows test; every row in turn is ``--rows all``.
Protocol A: the 300 TRAIN rows train. ``--dtw`` limits the DTW baselines
measured (comma-separated names of ``evaluate.DTW_VARIANTS``; default all).
``--table`` prints per (protocol, axis) the mean over the rows run, with the
rows listed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

PROJECT_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PROJECT_ROOT))

from workbench.recognition import evaluate  # noqa: E402

UCR = PROJECT_ROOT.parent / "shared" / "data" / "gestures" / "wiimote-ucr"


def run(out: Path, protocol: str, axes, rows, recipe: str, dtw) -> None:
    for axis in axes:
        train_x, train_y = evaluate.load_ucr(UCR, axis, "TRAIN")
        test_x, test_y = evaluate.load_ucr(UCR, axis, "TEST")
        train = evaluate._group(train_x, train_y)
        if protocol == "A":
            pieces = [(None, train)]
        else:
            count = min(len(items) for items in train.values())
            chosen = range(count) if rows == "all" else [int(r) for r in rows]
            pieces = [(r, {label: [items[r]] for label, items in train.items()}) for r in chosen]
        for row, train_set in pieces:
            start = time.time()
            report = evaluate._fit_and_test(train_set, test_x, test_y, recipe=recipe,
                                            dtw_variants=dtw)
            line = {"protocol": protocol, "axis": axis, "row": row, "recipe": recipe,
                    "accuracy": report["accuracy"],
                    "accepted_accuracy": report["accepted_accuracy"],
                    "rejected": report["rejected"], "dtw": report["dtw"],
                    "seconds": time.time() - start}
            with out.open("a", encoding="utf-8") as handle:
                handle.write(json.dumps(line) + "\n")
            print(json.dumps(line), flush=True)


def table(path: Path) -> str:
    groups: dict[tuple, list[dict]] = {}
    for text in path.read_text(encoding="utf-8").splitlines():
        if text.strip():
            line = json.loads(text)
            groups.setdefault((line["recipe"], line["protocol"], line["axis"]), []).append(line)
    out = ["| recipe | protocol | axis | rows | accuracy | accepted | strongest DTW |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for (recipe, protocol, axis), lines in sorted(groups.items()):
        names = set.intersection(*(set(line["dtw"]) for line in lines))
        dtw = {name: np.mean([line["dtw"][name] for line in lines]) for name in names}
        best = max(dtw, key=dtw.get)
        rows = ",".join(str(line["row"]) for line in lines) if protocol == "B" else "all 300"
        out.append(f"| {recipe} | {protocol} | {axis} | {rows} | "
                   f"{np.mean([line['accuracy'] for line in lines]):.3f} | "
                   f"{np.mean([line['accepted_accuracy'] for line in lines]):.3f} | "
                   f"{dtw[best]:.3f} ({best}) |")
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?")
    parser.add_argument("--table", metavar="OUT.jsonl")
    parser.add_argument("--protocol", choices=("A", "B"), default="B")
    parser.add_argument("--axes", default="X,Y,Z")
    parser.add_argument("--rows", default="0", help="comma-separated TRAIN rows, or 'all'")
    parser.add_argument("--recipe", default="default")
    parser.add_argument("--dtw", default=None)
    args = parser.parse_args(argv)
    if args.table:
        print(table(Path(args.table)))
        return 0
    if not args.out:
        parser.error("give OUT.jsonl or --table OUT.jsonl")
    rows = "all" if args.rows == "all" else args.rows.split(",")
    dtw = args.dtw.split(",") if args.dtw else None
    run(Path(args.out), args.protocol, args.axes.split(","), rows, args.recipe, dtw)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
