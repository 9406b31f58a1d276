"""The app starts whatever the recordings folder holds, and a label typed in the
Record step never becomes a path outside it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from workbench.capture.io import save_recording
from workbench.capture.recording import Recording
from workbench.ui.app import Workbench


def _recording(label="circle"):
    t = np.arange(40) / 100.0
    return Recording(t=t, accel=np.column_stack([np.sin(t), np.cos(t), np.ones(40)]), label=label)


def test_workbench_starts_with_damaged_files_and_sets_them_aside(tmp_path):
    folder = tmp_path / "recordings"
    folder.mkdir()
    save_recording(_recording(), folder / "circle-good.csv")
    (folder / "recognizer.npz").write_bytes(b"PK\x03\x04 not a zip at all")
    (folder / "broken.csv").write_text("# workbench-recording {\"label\": \"../../x\"}\nt,ax,ay,az\n")
    (folder / "deep.csv").write_text("# workbench-recording " + "[" * 20000 + "\n")
    bench = Workbench(recordings_dir=folder, realtime=False)  # no exception
    assert len(bench.state.recordings) == 1 and bench.state.recognizer is None
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["broken.csv.damaged", "circle-good.csv", "deep.csv.damaged",
                     "recognizer.npz.damaged"]
    record, train = bench.panel("record"), bench.panel("train")
    assert "broken.csv" in record.status.value and "deep.csv" in record.status.value
    assert "recognizer.npz" in train.status.value and "kept as" in train.status.value
    again = Workbench(recordings_dir=folder, realtime=False)  # the next start is clean
    assert "could not read" not in again.panel("record").status.value


def test_a_label_typed_in_the_record_step_stays_inside_the_folder(tmp_path):
    folder = tmp_path / "recordings"
    bench = Workbench(recordings_dir=folder, realtime=False)
    record = bench.panel("record")
    for label in ("../../escape", "/tmp/abs", "x" * 5000, "..", "a/b"):
        record.label.value = label
        with pytest.raises(ValueError, match="label"):
            record.run(record.keep, _recording(None))
        assert "label" in record.status.value
    assert not any(tmp_path.rglob("*.csv"))
    record.label.value = "wave"
    record.run(record.keep, _recording(None))
    saved = Path(record.last_path)
    assert saved.parent == folder.resolve() and saved.name.startswith("wave-")
    record.run(record.keep, _recording(None))  # same second, same index: a new name, no overwrite
    assert len(list(folder.glob("wave-*.csv"))) == 2


def test_a_bad_label_is_refused_before_the_capture_starts(tmp_path):
    bench = Workbench(recordings_dir=tmp_path / "recordings", realtime=False)
    record = bench.panel("record")
    record.source.value = "simulated"
    record.label.value = "x" * 5000
    with pytest.raises(ValueError, match="at most 64"):
        record.run(record.start)
    assert record.capture_thread is None  # nothing was recorded, so nothing is lost
