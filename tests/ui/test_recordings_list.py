"""The record step's list of recordings: each one viewed, replayed, relabelled and
deleted, the files and the session kept in step (no browser)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.capture import io as capture_io
from workbench.capture.simulated import simulate_gesture
from workbench.ui.app import Workbench
from workbench.ui.thumbnails import sparkline_points, sparkline_svg


def _bench(tmp_path, labels=("circle", "circle", "push")):
    folder = tmp_path / "recordings"
    bench = Workbench(recordings_dir=folder, realtime=False)
    record = bench.panel("record")
    for seed, label in enumerate(labels):
        record.label.value = label
        record.keep(simulate_gesture(label, seed=seed))
    return bench, record, folder


def _files(folder):
    return sorted(p.name for p in folder.glob("*.csv"))


def test_each_recording_has_a_row_with_its_three_axes(tmp_path):
    bench, record, folder = _bench(tmp_path)
    rows = record.recordings_list.row_widgets
    assert [row["recording"] for row in rows] == bench.state.recordings[::-1]  # newest first
    svg = rows[0]["box"].children[0].value
    assert svg.startswith("<svg") and svg.count("<polyline") == 3
    assert len(bench.state.recording_paths) == 3 and all(folder.joinpath(p).exists()
                                                         for p in bench.state.recording_paths)


def test_sparkline_scales_every_axis_into_the_box():
    t = np.linspace(0.0, 2.0, 500)
    values = np.vstack([np.sin(t), 3 * np.cos(t), t])
    rows = sparkline_points(t, values, 100, 40, pad=2)
    points = np.array([[float(v) for v in p.split(",")] for row in rows for p in row.split()])
    assert points[:, 0].min() == pytest.approx(2) and points[:, 0].max() <= 98.0
    assert points[:, 1].min() == pytest.approx(2) and points[:, 1].max() == pytest.approx(38, abs=0.5)
    assert len(rows[0].split()) <= 110  # about one point per pixel column, not 500
    with pytest.raises(ValueError, match="shape"):
        sparkline_svg(t, values)  # (3, n) is not (n, 3)


def test_relabel_moves_the_file_and_the_vocabulary(tmp_path):
    bench, record, folder = _bench(tmp_path)
    listing = record.recordings_list
    oldest = bench.state.recordings[0]
    old_path = listing.path_of(oldest)
    row = next(r for r in listing.row_widgets if r["recording"] is oldest)
    row["label"].value = "wave"
    row["relabel"].click()
    assert record.last_error is None
    new = bench.state.recordings[0]
    assert new.label == "wave" and new is not oldest
    assert not old_path.exists() and listing.path_of(new).name.startswith("wave-")
    assert capture_io.load_recording(listing.path_of(new)).label == "wave"
    assert len(bench.state.vocabulary["circle"]) == 1 and bench.state.vocabulary["wave"] == [new]
    assert "limb" not in record.status.value and "wave" in record.status.value
    assert len(_files(folder)) == 3


def test_a_bad_label_is_refused_and_nothing_moves(tmp_path):
    bench, record, folder = _bench(tmp_path)
    before = _files(folder)
    row = record.recordings_list.row_widgets[0]
    row["label"].value = "../../etc"
    row["relabel"].click()  # a button's callback error is shown, not raised
    assert type(record.last_error).__name__ == "LabelError"
    assert "LabelError" in record.status.value
    assert _files(folder) == before and bench.state.recordings[-1].label == "push"


def test_delete_asks_first_and_removes_only_that_file(tmp_path):
    bench, record, folder = _bench(tmp_path)
    listing = record.recordings_list
    (folder / "notes.txt").write_text("mine")
    target = bench.state.recordings[1]
    path = listing.path_of(target)
    row = next(r for r in listing.row_widgets if r["recording"] is target)
    row["delete"].click()
    assert path.exists() and listing.confirm.layout.display is None  # asked, nothing deleted
    assert path.name in listing.confirm_text.value
    listing.confirm_no.click()
    assert path.exists() and listing.confirm.layout.display == "none"
    row = next(r for r in listing.row_widgets if r["recording"] is target)
    row["delete"].click()
    listing.confirm_yes.click()
    assert record.last_error is None
    assert not path.exists() and len(_files(folder)) == 2 and (folder / "notes.txt").exists()
    assert all(r is not target for r in bench.state.recordings)
    assert len(bench.state.vocabulary["circle"]) == 1 and len(bench.state.recording_paths) == 2
    assert len(listing.row_widgets) == 2


def test_replay_draws_it_and_recognises_it_again(tmp_path):
    bench, record, _ = _bench(tmp_path)
    seen = []
    listing = record.recordings_list
    listing.on_replay.insert(0, lambda recording: seen.append(recording) or "heard")
    oldest = bench.state.recordings[0]
    next(r for r in listing.row_widgets if r["recording"] is oldest)["replay"].click()
    assert seen == [oldest]
    np.testing.assert_allclose(np.asarray(record.live_lines.y), oldest.accel.T)
    assert "heard" in record.status.value
    # The app's listener: no recognizer yet, nothing to say; once trained, the answer.
    recognize = bench.panel("recognize")
    assert recognize.recognize_again(oldest) is None
    bench.state.recognizer = _FakeRecognizer()
    note = recognize.recognize_again(oldest)
    assert note.startswith("recognized as ") and bench.state.performed is oldest


class _FakePrediction:
    label = best_label = "circle"
    accepted = True
    log_likelihoods = {"circle": -10.0, "push": -30.0}
    per_frame = -1.0
    threshold = float("-inf")
    ranking = ["circle", "push"]


class _FakeRecognizer:
    def predict(self, recording):
        return _FakePrediction()


def test_reloaded_recordings_keep_their_files(tmp_path):
    _, _, folder = _bench(tmp_path)
    again = Workbench(recordings_dir=folder, realtime=False)
    listing = again.panel("record").recordings_list
    assert sorted(listing.path_of(r).name for r in again.state.recordings) == _files(folder)
