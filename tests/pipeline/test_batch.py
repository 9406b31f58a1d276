"""Batch runs: a folder of clips, worker processes, resume, the summary table."""

from __future__ import annotations

import importlib.util
import json
import shutil

import numpy as np
import pytest

from conftest import SAMPLE_DATA
from workbench.cli import main
from workbench.motion.bvh import load_bvh
from workbench.pipeline.batch import BatchJob, find_clips, run_batch, summary_table
from workbench.pipeline.core import load_clip, make_order, run


@pytest.fixture
def clips(tmp_path):
    folder = tmp_path / "clips"
    folder.mkdir()
    for name in ("wave", "punch"):
        shutil.copy(SAMPLE_DATA / "clips" / f"{name}.bvh", folder / f"{name}.bvh")
    (folder / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n", encoding="utf-8")
    (folder / "notes.txt").write_text("not a clip", encoding="utf-8")
    return folder


def test_every_clip_is_exaggerated_and_a_bad_one_is_reported(clips, tmp_path):
    out = tmp_path / "out"
    job = BatchJob("right_arm", 3.0, 1.0, 1.0, method="smooth")
    rows = run_batch(job, clips, out, jobs=2, progress=None)
    assert [r["clip"] for r in rows] == ["broken.bvh", "punch.bvh", "wave.bvh"]  # clip order, not finish order
    assert [r["status"] for r in rows] == ["failed", "done", "done"]
    assert "broken.bvh" in rows[0]["error"]
    # The written clip is what the pipeline gives for that clip alone.
    alone = run(load_clip(clips / "wave.bvh"), make_order("right_arm", 3.0, 1.0, 1.0, "smooth"), "smooth")
    from workbench.motion.kinematics import forward_kinematics

    written = load_bvh(out / "wave.bvh")
    names = alone.motion.skeleton.names
    positions = forward_kinematics(written)[:, [written.skeleton.index(n) for n in names]]
    assert np.abs(positions - alone.result.positions).max() < 1e-4 * np.ptp(alone.result.original)
    summary = json.loads((out / "wave.json").read_text())
    assert summary["method"] == "smooth" and summary["frames_changed"] == rows[2]["frames_changed"]
    assert set(json.loads((out / "wave.camera.json").read_text())) >= {"position", "target", "up"}
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(rows))
    assert not list(out.glob(".*.tmp"))  # no temporary file left behind
    table = summary_table(rows)
    assert "wave.bvh" in table and "3 clips: 2 done, 0 skipped (already there), 1 failed" in table


def test_resume_skips_finished_clips_and_redoes_the_rest(clips, tmp_path):
    (clips / "broken.bvh").unlink()
    out = tmp_path / "out"
    job = BatchJob("right_arm", 2.0, 0.5, 1.0)
    run_batch(job, clips, out, progress=None)
    punch_written = (out / "punch.bvh").stat().st_mtime_ns
    (out / "wave.json").unlink()  # as if the run had stopped before wave was finished
    rows = run_batch(job, clips, out, progress=None)
    assert {r["clip"]: r["status"] for r in rows} == {"punch.bvh": "skipped", "wave.bvh": "done"}
    assert (out / "punch.bvh").stat().st_mtime_ns == punch_written
    rows = run_batch(job, clips, out, resume=False, progress=None)
    assert [r["status"] for r in rows] == ["done", "done"]


def test_cli_on_a_folder(clips, tmp_path, capsys):
    (clips / "broken.bvh").unlink()
    out = tmp_path / "out"
    args = ["exaggerate", str(clips), "--group", "right_arm", "--magnitude", "3", "--start", "1",
            "--duration", "1", "-o", str(out), "--jobs", "2"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "2 clips: 2 done" in captured.out and "2/2" in captured.err  # the table and the progress bar
    assert main(args + ["--json"]) == 0
    assert [r["status"] for r in json.loads(capsys.readouterr().out)["clips"]] == ["skipped", "skipped"]
    assert main(args + ["--glb", str(tmp_path / "x.glb")]) == 1
    assert "glTF export is for one clip" in capsys.readouterr().err
    assert main(args + ["--jobs", "0"]) == 1
    assert "--jobs must be at least 1" in capsys.readouterr().err
    assert main(["exaggerate", str(clips), "--group", "right_arm", "--magnitude", "3", "--duration", "1",
                 "-o", str(clips)]) == 1
    assert "must not be the folder of clips" in capsys.readouterr().err


def test_a_folder_without_clips(tmp_path):
    with pytest.raises(ValueError, match="no .bvh clips"):
        find_clips(tmp_path)


@pytest.mark.skipif(importlib.util.find_spec("distributed") is not None, reason="Dask is installed here")
def test_scheduler_without_dask_says_what_to_install(clips, tmp_path):
    with pytest.raises(ValueError, match=r"pip install 'cartoon-motion-workbench\[dask\]'"):
        run_batch(BatchJob("right_arm", 2.0, 0.5, 1.0), clips, tmp_path / "out", scheduler="tcp://127.0.0.1:1",
                  progress=None)
