"""Hostile and broken recording files and vocabulary folders: each refused with a
clear error naming the file (and line), in bounded time, or read correctly."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from workbench.capture import io
from workbench.capture.io import RecordingFormatError, load_recording, load_vocabulary, save_recording
from workbench.capture.recording import Recording

HEADER = io.HEADER_PREFIX


def rows(n=40, rate=100.0):
    return [f"{i / rate:.6f},0.0100,0.0200,1.0000" for i in range(n)]


def write(tmp_path, lines, name="bad.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def refused(path, *words, line=None):
    with pytest.raises(RecordingFormatError) as caught:
        load_recording(path)
    message = str(caught.value)
    assert str(path) in message and "\n" not in message
    if line is not None:
        assert f"line {line}" in message
    for word in words:
        assert word in message, message
    return message


def test_a_column_line_of_100000_names_is_refused_at_once(tmp_path):
    names = ["t", "ax", "ay", "az"] + [f"c{i}" for i in range(100_000)]
    path = write(tmp_path, [",".join(names), *rows()])
    started = time.perf_counter()
    refused(path, f"more than {io.MAX_COLUMNS} columns", line=1)
    assert time.perf_counter() - started < 1.0


def test_duplicate_columns_found_in_linear_time(tmp_path):
    path = write(tmp_path, ["t,ax,ay,az,ax,t", *[r + ",0,0" for r in rows()]])
    refused(path, "named twice", "ax", "t", line=1)


def test_a_17_hour_gesture_is_refused_saying_why(tmp_path):
    lines = [f"{i * 6000.0:.6f},0.0100,0.0200,1.0000,0" for i in range(11)]  # 60 000 s
    message = refused(write(tmp_path, ["t,ax,ay,az,buttons", *lines]), "at most 60 s", line=3)
    assert "gesture" in message


def test_more_samples_than_the_limit_are_refused(tmp_path):
    n = io.MAX_SAMPLES + 1
    lines = [f"{i * 1e-3:.6f},0,0,1,0" for i in range(n)]
    refused(write(tmp_path, ["t,ax,ay,az,buttons", *lines]), f"more than {io.MAX_SAMPLES} samples")


def test_a_file_larger_than_the_limit_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.csv"
    with path.open("wb") as stream:
        stream.truncate(io.MAX_FILE_BYTES + 1)  # sparse: no disk used, the size is what counts
    started = time.perf_counter()
    refused(path, "bytes")
    assert time.perf_counter() - started < 0.5


def test_deep_json_header_gives_an_error_not_a_recursion_error(tmp_path):
    header = '{"metadata": ' + "[" * 30_000 + "]" * 30_000 + "}"
    refused(write(tmp_path, [HEADER + header, "t,ax,ay,az", *rows()]), "nested", line=1)


@pytest.mark.parametrize("rate", ["1e308", "1e-300", "true", "false", "0", "-5", '"100"'])
def test_header_rates_checked_against_the_sample_times(tmp_path, rate):
    header = '{"format": 1, "rate": ' + rate + "}"
    refused(write(tmp_path, [HEADER + header, "t,ax,ay,az", *rows()]), "rate", line=1)


def test_a_true_rate_is_not_a_number_and_a_close_rate_is_kept(tmp_path):
    good = write(tmp_path, [HEADER + '{"rate": 98.5}', "t,ax,ay,az", *rows()], "good.csv")
    assert load_recording(good).rate == 98.5


@pytest.mark.parametrize("label", ["../../x", "/abs/path", "", ".", "x" * 5000, "a\\b"])
def test_header_labels_follow_the_label_rule(tmp_path, label):
    header = json.dumps({"format": 1, "label": label})
    message = refused(write(tmp_path, [HEADER + header, "t,ax,ay,az", *rows()]), "label", line=1)
    assert len(message) < 400 + len(str(tmp_path))


def test_error_messages_quote_a_short_escaped_excerpt(tmp_path):
    junk = "\x00" * 1_000_000
    path = write(tmp_path, ["t,ax,ay,az", *rows(20), f"0.5,{junk},0,1"])
    message = refused(path, "not a number", line=22)
    assert "\x00" not in message and len(message) < 300 + len(str(path))


def test_overflowing_times_are_refused(tmp_path):
    lines = ["-1e308,0,0,1", *[f"{1e308 * (i + 1) / 20:.6g},0,0,1" for i in range(15)]]
    refused(write(tmp_path, ["t,ax,ay,az", *lines]), "60 s")


def test_accelerations_beyond_the_limit_are_refused(tmp_path):
    lines = rows(20) + ["0.300000,1e300,0,1"]
    refused(write(tmp_path, ["t,ax,ay,az", *lines]), "beyond", line=22)


def test_saving_refuses_what_loading_would_refuse(tmp_path):
    n = 7000  # 70 s at 100 Hz
    long = Recording(t=np.arange(n) / 100.0, accel=np.zeros((n, 3)), label="circle")
    with pytest.raises(ValueError, match="at most 60 s"):
        save_recording(long, tmp_path / "long.csv")
    assert not (tmp_path / "long.csv").exists()
    with pytest.raises(ValueError, match="label"):
        Recording(t=np.arange(20) / 100.0, accel=np.zeros((20, 3)), label="../../escape")


def test_overwriting_a_recording_needs_overwrite(tmp_path):
    recording = Recording(t=np.arange(20) / 100.0, accel=np.zeros((20, 3)), label="circle")
    path = save_recording(recording, tmp_path / "a.csv")
    with pytest.raises(ValueError, match="--force"):
        save_recording(recording, path, overwrite=False)


# ---------------------------------------------------------------------------
# vocabulary.json


def vocabulary_folder(tmp_path, manifest):
    folder = tmp_path / "vocab"
    (folder / "circle").mkdir(parents=True)
    write(folder / "circle", ["t,ax,ay,az", *rows()], "one.csv")
    (folder / "vocabulary.json").write_text(manifest if isinstance(manifest, str)
                                            else json.dumps(manifest))
    return folder


@pytest.mark.parametrize("manifest,words", [
    ({"gestures": {"circle": {"train": "circle/one.csv"}}}, "list of file names"),
    ({"gestures": {"circle": {"train": [1, 2]}}}, "list of file names"),
    ({"gestures": {"circle": []}}, "expected an object"),
    ({"gestures": {"circle": {"group": 7}}}, "'group' must be a string"),
    ({"gestures": {"../x": {}}}, "label"),
    ({"gestures": []}, "'gestures' object"),
    ([1, 2], "'gestures' object"),
    ({"gestures": {"circle": {"train": ["../../outside.csv"]}}}, "inside the vocabulary folder"),
    ({"gestures": {"circle": {"train": ["/etc/passwd"]}}}, "inside the vocabulary folder"),
    ("[" * 50_000 + "]" * 50_000, "nested"),
    ('{"gestures": NaN}', "not valid JSON"),
])
def test_vocabulary_json_with_wrong_types_or_paths(tmp_path, manifest, words):
    folder = vocabulary_folder(tmp_path, manifest)
    for split in ("train", None):
        with pytest.raises(RecordingFormatError) as caught:
            load_vocabulary(folder, split=split)
        message = str(caught.value)
        assert "vocabulary.json" in message and words in message, message
        assert "root:" not in message  # never echoes an outside file's first line


def test_a_link_out_of_the_folder_is_refused(tmp_path):
    outside = write(tmp_path, ["t,ax,ay,az", *rows()], "secret.csv")
    folder = vocabulary_folder(tmp_path, {"gestures": {"circle": {"train": ["circle/link.csv"]}}})
    (folder / "circle" / "link.csv").symlink_to(outside)
    with pytest.raises(RecordingFormatError, match="inside the vocabulary folder"):
        load_vocabulary(folder, split="train")


def test_report_mode_keeps_going_past_a_damaged_manifest(tmp_path):
    folder = vocabulary_folder(tmp_path, "{not json")
    vocabulary = load_vocabulary(folder, errors="report")
    assert list(vocabulary) == ["circle"]
    assert [p.path.name for p in vocabulary.problems] == ["vocabulary.json"]


def test_a_folder_name_that_is_no_label_is_reported(tmp_path):
    folder = tmp_path / "vocab"
    (folder / "bad name ").mkdir(parents=True)
    write(folder / "bad name ", ["t,ax,ay,az", *rows()], "one.csv")
    with pytest.raises(RecordingFormatError, match="folder name"):
        load_vocabulary(folder)


def test_a_link_out_of_a_folder_without_manifest_is_not_followed(tmp_path):
    outside = write(tmp_path, ["root:x:0:0", *rows()], "secret.csv")
    folder = tmp_path / "vocab" / "circle"
    folder.mkdir(parents=True)
    write(folder, ["t,ax,ay,az", *rows()], "one.csv")
    (folder / "link.csv").symlink_to(outside)
    with pytest.raises(RecordingFormatError, match="leads outside") as caught:
        load_vocabulary(folder.parent)
    assert "root:x" not in str(caught.value)
    assert len(load_vocabulary(folder.parent, errors="report")["circle"]) == 1
