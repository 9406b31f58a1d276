"""Batch runs: one order applied to every clip of a folder.

    workbench exaggerate CLIPS/ --group right_arm --magnitude 3 --start 1 --duration 1 -o OUT/ \\
        [--jobs N] [--scheduler ADDRESS] [--method ...] [camera options]

For every ``CLIPS/<name>.bvh`` the pipeline writes ``OUT/<name>.bvh`` (the
exaggerated clip), ``OUT/<name>.camera.json`` (the automatic camera) and, last,
``OUT/<name>.json`` (the clip's summary). The summary is the mark of a finished
clip: a run that is stopped and started again skips every clip whose summary
is there (resume), and redoes the others. Each file is written to a temporary
name in ``OUT`` and renamed into place, so an interrupted run never leaves a
half-written file under a final name. ``OUT/summary.json`` lists every clip of
the run, done, skipped or failed; a clip that fails (a window outside it, a
broken file) is reported and the others go on.

The clips run in ``--jobs`` worker processes (``concurrent.futures``; each clip
is independent and pure numpy, so processes scale with the cores), or on a Dask
cluster with ``--scheduler ADDRESS`` (the optional ``dask`` extra: the same
function is submitted to ``distributed.Client``).
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from workbench.storage import atomic_write

__all__ = ["BatchJob", "find_clips", "run_one", "run_batch", "summary_table"]

SUMMARY_NAME = "summary.json"


def find_clips(folder) -> list[Path]:
    """The BVH files directly in ``folder``, sorted by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{folder}: not a folder of clips")
    clips = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".bvh" and p.is_file())
    if not clips:
        raise ValueError(f"{folder}: no .bvh clips in this folder")
    return clips


def _write_atomic(path: Path, data: bytes) -> None:
    atomic_write(path, data, what="batch summary")


class BatchJob:
    """The order and options shared by every clip of a batch (picklable for worker processes)."""

    def __init__(self, group: str, magnitude: float, start: float, duration: float, *, method: str = "paper",
                 ground: bool = True, camera_distance: float | None = None, weighted: bool = False,
                 camera_side: str = "facing"):
        from workbench.pipeline.core import check_method

        self.group, self.magnitude, self.start, self.duration = group, float(magnitude), float(start), float(duration)
        self.method = check_method(method)
        self.ground, self.camera_distance, self.weighted, self.camera_side = (
            bool(ground), camera_distance, bool(weighted), camera_side)

    def outputs(self, clip: Path, out_dir: Path) -> dict:
        stem = Path(clip).stem
        return {"bvh": out_dir / f"{stem}.bvh", "camera": out_dir / f"{stem}.camera.json",
                "summary": out_dir / f"{stem}.json"}


def run_one(job: BatchJob, clip, out_dir) -> dict:
    """Exaggerate one clip into ``out_dir``; returns its row (never raises for a bad clip)."""
    from workbench.motion.bvh import format_bvh
    from workbench.pipeline.core import exported_motion, load_clip, make_order, run

    clip, out_dir = Path(clip), Path(out_dir)
    paths = job.outputs(clip, out_dir)
    began = time.perf_counter()
    row = {"clip": clip.name, "output": paths["bvh"].name}
    try:
        order = make_order(job.group, job.magnitude, job.start, job.duration, job.method)
        outcome = run(load_clip(clip), order, job.method, ground=job.ground, camera_distance=job.camera_distance,
                      weighted=job.weighted, camera_side=job.camera_side)
        _write_atomic(paths["bvh"], format_bvh(exported_motion(outcome.result, outcome.clip)).encode("utf-8"))
        _write_atomic(paths["camera"], (outcome.camera.to_json() + "\n").encode("utf-8"))
        summary = dict(outcome.summary, output=str(paths["bvh"]), camera_file=str(paths["camera"]))
        _write_atomic(paths["summary"], (json.dumps(summary, default=float) + "\n").encode("utf-8"))
        stretch = summary["largest_stretch"]
        row.update(status="done", frames_changed=summary["frames_changed"],
                   largest_stretch=round(stretch["ratio"], 3) if stretch else 1.0,
                   negative_factor_frames=summary["negative_factor"]["frames"], fallbacks=summary["fallbacks"])
    except (ValueError, OSError) as error:
        row.update(status="failed", error=str(error))
    row["seconds"] = round(time.perf_counter() - began, 4)
    return row


def _progress(done: int, total: int, row: dict, stream) -> None:
    width = 30
    filled = int(round(width * done / total))
    stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {row['clip'][:40]:<40} "
                 f"{row['status']:<7}")
    if done == total:
        stream.write("\n")
    stream.flush()


def run_batch(job: BatchJob, clips_dir, out_dir, *, jobs: int = 1, scheduler: str | None = None,
              resume: bool = True, progress=sys.stderr) -> list[dict]:
    """Run ``job`` on every clip of ``clips_dir``; returns one row per clip, in clip order.

    jobs : worker processes (1 runs in this process)
    scheduler : a Dask scheduler address; the clips then run on that cluster
    resume : skip clips whose summary file already exists in ``out_dir``
    progress : a text stream for the progress bar, or None
    """
    if jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {jobs}")
    clips = find_clips(clips_dir)
    out_dir = Path(out_dir)
    if out_dir.resolve() == Path(clips_dir).resolve():
        raise ValueError(f"{out_dir}: the output folder must not be the folder of clips")
    out_dir.mkdir(parents=True, exist_ok=True)
    rows, todo = {}, []
    for clip in clips:
        if resume and job.outputs(clip, out_dir)["summary"].exists():
            rows[clip] = {"clip": clip.name, "output": job.outputs(clip, out_dir)["bvh"].name, "status": "skipped"}
        else:
            todo.append(clip)
    done = len(rows)
    if progress is not None and rows:
        progress.write(f"{done} of {len(clips)} clips already finished in {out_dir}: skipped\n")
    for clip, row in _execute(job, todo, out_dir, jobs, scheduler):
        rows[clip] = row
        done += 1
        if progress is not None:
            _progress(done, len(clips), row, progress)
    ordered = [rows[clip] for clip in clips]
    _write_atomic(out_dir / SUMMARY_NAME, (json.dumps(ordered, indent=1, default=float) + "\n").encode("utf-8"))
    return ordered


def _execute(job, clips, out_dir, jobs, scheduler):
    """(clip, row) pairs as the clips finish."""
    if not clips:
        return
    if scheduler is not None:
        try:
            from distributed import Client, as_completed as dask_completed
        except ImportError:
            raise ValueError("--scheduler needs Dask: pip install 'cartoon-motion-workbench[dask]'") from None
        with Client(scheduler) as client:
            futures = {client.submit(run_one, job, str(clip), str(out_dir), pure=False): clip for clip in clips}
            for future in dask_completed(futures):
                yield futures[future], future.result()
        return
    if jobs == 1:
        for clip in clips:
            yield clip, run_one(job, clip, out_dir)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_one, job, clip, out_dir): clip for clip in clips}
        for future in as_completed(futures):
            yield futures[future], future.result()


def summary_table(rows: list[dict]) -> str:
    """The rows as a plain-text table (one line per clip, then the totals)."""
    header = ("clip", "status", "frames changed", "largest stretch", "F<0 frames", "seconds")
    lines = [header]
    for row in rows:
        if row["status"] == "done":
            lines.append((row["clip"], "done", str(row["frames_changed"]), f"x{row['largest_stretch']:.2f}",
                          str(row["negative_factor_frames"]), f"{row['seconds']:.2f}"))
        else:
            seconds = f"{row['seconds']:.2f}" if "seconds" in row else ""
            lines.append((row["clip"], row["status"], row.get("error", ""), "", "", seconds))
    widths = [max(len(line[i]) for line in lines if i < len(line)) for i in range(len(header))]
    text = ["  ".join(cell.ljust(width) for cell, width in zip(line, widths)).rstrip() for line in lines]
    counts = {status: sum(row["status"] == status for row in rows) for status in ("done", "skipped", "failed")}
    text.append(f"{len(rows)} clips: {counts['done']} done, {counts['skipped']} skipped (already there), "
                f"{counts['failed']} failed")
    return "\n".join(text)
