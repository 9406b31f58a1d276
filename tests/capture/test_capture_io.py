"""Recording files and vocabulary folders: round trips and every format error."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.capture import io
from workbench.capture.io import (
    RecordingFormatError, format_recording, load_recording, load_vocabulary, parse_recording,
    save_recording,
)
from workbench.capture.recording import BUTTON_A, BUTTON_B, Recording


def make_recording(n=40, label="circle", rate=100.0, seed=0) -> Recording:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    accel = np.column_stack([np.sin(t * 7), np.cos(t * 5), 1.0 + 0.1 * rng.standard_normal(n)])
    buttons = np.zeros(n, dtype=np.int64)
    buttons[n // 4: 3 * n // 4] = BUTTON_B
    return Recording(t=t, accel=np.round(accel, 4), buttons=buttons, label=label,
                     source="simulated", device="simulated remote",
                     calibration={"zero": [531, 520, 536], "one_g": [636, 628, 638],
                                  "origin": "eeprom-0x16"},
                     rate=rate, metadata={"seed": seed})


def lines_of(recording) -> list[str]:
    return format_recording(recording).splitlines()


def write(tmp_path, name, lines) -> object:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_round_trip_keeps_everything(tmp_path):
    original = make_recording()
    path = save_recording(original, tmp_path / "sub" / "c.csv")
    loaded = load_recording(path)
    np.testing.assert_allclose(loaded.t, original.t, atol=1e-6)
    np.testing.assert_allclose(loaded.accel, original.accel, atol=1e-4)
    np.testing.assert_array_equal(loaded.buttons, original.buttons)
    assert (loaded.label, loaded.source, loaded.device, loaded.rate) == (
        "circle", "simulated", "simulated remote", 100.0)
    assert loaded.calibration == original.calibration
    assert loaded.metadata == {"seed": 0}
    # Writing what was read gives the same bytes: the format is stable.
    assert format_recording(loaded) == path.read_text(encoding="utf-8")
    assert not list(tmp_path.glob("sub/.*.tmp"))


def test_header_is_one_json_line(tmp_path):
    first, second = lines_of(make_recording())[:2]
    assert first.startswith("# workbench-recording {")
    assert json.loads(first[len("# workbench-recording "):])["format"] == 1
    assert second == "t,ax,ay,az,buttons"


def test_file_without_header_or_buttons_takes_rate_from_time_steps(tmp_path):
    rows = [f"{i * 0.02:.2f},0,0,1" for i in range(12)]
    path = write(tmp_path, "plain.csv", ["t,ax,ay,az", *rows])
    recording = load_recording(path)
    assert recording.rate == pytest.approx(50.0)
    assert recording.label is None and recording.buttons.sum() == 0


def test_windows_line_ends_and_byte_order_mark(tmp_path):
    original = make_recording()
    path = tmp_path / "excel.csv"
    path.write_bytes(b"\xef\xbb\xbf" + format_recording(original).replace("\n", "\r\n").encode())
    loaded = load_recording(path)
    assert loaded.label == "circle" and loaded.n_samples == original.n_samples


def test_columns_in_any_order_extra_columns_ignored(tmp_path):
    rows = [f"{i},{0.01 * i:.2f},0.5,0.25,-1,4" for i in range(12)]
    path = write(tmp_path, "order.csv", ["temperature,t,az,ay,ax,buttons", *rows])
    recording = load_recording(path)
    np.testing.assert_allclose(recording.accel[0], [-1, 0.25, 0.5])
    assert recording.buttons[0] == BUTTON_B


def expect_error(tmp_path, lines, line, *words):
    path = write(tmp_path, "bad.csv", lines)
    with pytest.raises(RecordingFormatError) as caught:
        load_recording(path)
    error = caught.value
    assert error.line == line
    message = str(error)
    assert str(path) in message
    if line is not None:
        assert f"line {line}" in message
    for word in words:
        assert word in message
    return error


def test_missing_column_names_file_and_line(tmp_path):
    lines = lines_of(make_recording())
    lines[1] = "t,ax,az,buttons"
    lines[2:] = [",".join(row.split(",")[:2] + row.split(",")[3:]) for row in lines[2:]]
    expect_error(tmp_path, lines, 2, "missing column", "ay")


def test_non_numeric_value(tmp_path):
    lines = lines_of(make_recording())
    fields = lines[7].split(",")
    fields[2] = "abc"
    lines[7] = ",".join(fields)
    expect_error(tmp_path, lines, 8, "'ay'", "'abc'", "not a number")


@pytest.mark.parametrize("value", ["nan", "inf", "-Infinity"])
def test_non_finite_value(tmp_path, value):
    lines = lines_of(make_recording())
    fields = lines[10].split(",")
    fields[3] = value
    lines[10] = ",".join(fields)
    expect_error(tmp_path, lines, 11, "'az'", "not finite")


def test_time_not_increasing(tmp_path):
    lines = lines_of(make_recording())
    lines[6] = lines[5]
    error = expect_error(tmp_path, lines, 7, "does not increase", "line 6")
    assert error.reason.startswith("time")


def test_too_few_samples(tmp_path):
    lines = lines_of(make_recording())[: 2 + io.MIN_SAMPLES - 1]
    expect_error(tmp_path, lines, None, f"{io.MIN_SAMPLES - 1} samples", "at least")


def test_wrong_field_count_and_bad_buttons(tmp_path):
    lines = lines_of(make_recording())
    lines[4] = lines[4] + ",7"
    expect_error(tmp_path, lines, 5, "expected 5 fields")
    lines = lines_of(make_recording())
    lines[4] = lines[4].rsplit(",", 1)[0] + ",1.5"
    expect_error(tmp_path, lines, 5, "'buttons'", "whole number")
    lines[4] = lines[4].rsplit(",", 1)[0] + ",70000"
    expect_error(tmp_path, lines, 5, "16-bit")


@pytest.mark.parametrize("header, words", [
    ("{not json", ("not valid JSON",)),
    ('{"format": 9}', ("format version 9",)),
    ('{"rate": -5}', ("'rate'", "positive")),
    ('{"calibration": {"zero": [1, 2]}}', ("'calibration'",)),
    ('{"label": 3}', ("'label'",)),
    ('{"metadata": [1]}', ("'metadata'",)),
])
def test_bad_header(tmp_path, header, words):
    lines = lines_of(make_recording())
    lines[0] = "# workbench-recording " + header
    expect_error(tmp_path, lines, 1, *words)


def test_no_column_line_and_not_utf8(tmp_path):
    expect_error(tmp_path, ["# only a comment"], None, "no column names")
    path = tmp_path / "binary.csv"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(RecordingFormatError, match="UTF-8"):
        load_recording(path)


def test_save_refuses_what_it_could_not_read_back(tmp_path):
    good = make_recording()
    accel = good.accel.copy()
    accel[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        save_recording(Recording(t=good.t, accel=accel), tmp_path / "x.csv")
    with pytest.raises(ValueError, match="1 us"):
        save_recording(Recording(t=np.arange(20) * 1e-8, accel=np.zeros((20, 3))),
                       tmp_path / "y.csv")
    assert not list(tmp_path.iterdir())


def test_parse_recording_names_the_given_path():
    with pytest.raises(RecordingFormatError, match=r"^memory.csv: 0 samples"):
        parse_recording("t,ax,ay,az\n", "memory.csv")


def make_folder(tmp_path):
    folder = tmp_path / "vocab"
    for label in ("circle", "shake"):
        for i in range(2):
            save_recording(make_recording(label=label, seed=i), folder / f"{label}_{i}.csv")
    # A header-less file takes its label from its subfolder.
    rows = [f"{i * 0.01:.2f},0,0,1" for i in range(12)]
    write(folder / "push", "p0.csv", ["t,ax,ay,az", *rows])
    manifest = {"format": 1, "gestures": {
        "circle": {"group": "full_body", "train": ["circle_0.csv"], "test": ["circle_1.csv"]},
        "shake": {"group": "head", "train": ["shake_0.csv"], "test": ["shake_1.csv"]},
        "push": {"group": "right_arm", "train": ["push/p0.csv"], "test": []},
    }}
    (folder / "vocabulary.json").write_text(json.dumps(manifest), encoding="utf-8")
    return folder


def test_vocabulary_folder(tmp_path):
    folder = make_folder(tmp_path)
    vocabulary = load_vocabulary(folder)
    assert sorted(vocabulary) == ["circle", "push", "shake"]
    assert [r.metadata["seed"] for r in vocabulary["circle"]] == [0, 1]
    assert vocabulary["push"][0].label == "push"
    assert vocabulary.groups == {"circle": "full_body", "shake": "head", "push": "right_arm"}
    assert [p.name for p in vocabulary.files["shake"]] == ["shake_0.csv", "shake_1.csv"]
    assert vocabulary.problems == []


def test_vocabulary_split(tmp_path):
    folder = make_folder(tmp_path)
    train = load_vocabulary(folder, split="train")
    test = load_vocabulary(folder, split="test")
    assert {k: len(v) for k, v in train.items()} == {"circle": 1, "shake": 1, "push": 1}
    assert {k: len(v) for k, v in test.items()} == {"circle": 1, "shake": 1}
    assert test["circle"][0].metadata["seed"] == 1


def test_malformed_file_beside_good_ones(tmp_path):
    folder = make_folder(tmp_path)
    lines = lines_of(make_recording(label="circle"))
    lines[9] = lines[9].replace(",", ",x", 1)
    write(folder, "circle_broken.csv", lines)
    with pytest.raises(RecordingFormatError, match=r"circle_broken\.csv, line 10"):
        load_vocabulary(folder)
    vocabulary = load_vocabulary(folder, errors="report")
    assert len(vocabulary["circle"]) == 2 and len(vocabulary["shake"]) == 2
    assert [p.path.name for p in vocabulary.problems] == ["circle_broken.csv"]
    assert "line 10" in vocabulary.problems[0].message


def test_vocabulary_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_vocabulary(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no recordings"):
        load_vocabulary(tmp_path / "empty")
    save_recording(make_recording(), tmp_path / "empty" / "a.csv")
    with pytest.raises(ValueError, match="needs a vocabulary.json"):
        load_vocabulary(tmp_path / "empty", split="train")
    with pytest.raises(ValueError, match="errors must be"):
        load_vocabulary(tmp_path / "empty", errors="ignore")
    unlabeled = tmp_path / "unlabeled"
    write(unlabeled, "x.csv", ["t,ax,ay,az", *[f"{i},0,0,1" for i in range(12)]])
    with pytest.raises(RecordingFormatError, match="no label"):
        load_vocabulary(unlabeled)
    (unlabeled / "vocabulary.json").write_text("{", encoding="utf-8")
    with pytest.raises(RecordingFormatError, match="vocabulary.json, line 1"):
        load_vocabulary(unlabeled)


def test_missing_listed_file_is_reported(tmp_path):
    folder = make_folder(tmp_path)
    (folder / "shake_1.csv").unlink()
    with pytest.raises(OSError):
        load_vocabulary(folder, split="test")
    test = load_vocabulary(folder, split="test", errors="report")
    assert "shake" not in test and [p.path.name for p in test.problems] == ["shake_1.csv"]


def test_recording_press_window_and_trim():
    recording = make_recording(n=40)
    assert recording.press_window() == (10, 30)
    assert recording.press_window(BUTTON_A) == (0, 40)
    trimmed = recording.trimmed()
    assert trimmed.n_samples == 20 and trimmed.t[0] == 0.0 and trimmed.pressed().all()
    assert recording.duration == pytest.approx(0.4)
    with pytest.raises(ValueError, match="shape"):
        Recording(t=np.arange(3), accel=np.zeros((4, 3)))
    with pytest.raises(ValueError):
        recording.accel[0, 0] = 5.0


def test_relabel_renames_the_file_and_rewrites_its_label(tmp_path):
    first = io.save_recording(make_recording(label="circle"), tmp_path / "circle-20260101-120000-000.csv")
    taken = io.save_recording(make_recording(label="wave", seed=1), tmp_path / "wave-20260101-120000-000.csv")
    relabelled, path = io.relabel_recording(first, "wave", tmp_path)
    assert relabelled.label == "wave"
    assert path.name == "wave-20260101-120000-001.csv"  # the same stamp; the taken index skipped
    assert not first.exists() and taken.exists()
    reloaded = io.load_recording(path)
    assert reloaded.label == "wave"
    np.testing.assert_array_equal(reloaded.accel, make_recording().accel)
    assert io.load_recording(taken).label == "wave"  # the other file untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, taken.name])


def test_relabel_refuses_a_bad_label_and_keeps_the_file(tmp_path):
    path = io.save_recording(make_recording(), tmp_path / "circle-20260101-120000-000.csv")
    before = path.read_bytes()
    for label in ("../x", "", "a/b", ".hidden"):
        with pytest.raises(ValueError, match="new label: label"):
            io.relabel_recording(path, label, tmp_path)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == [path.name]
    # A name that is not the workbench's own pattern gets a fresh stamp.
    odd = io.save_recording(make_recording(), tmp_path / "mine.csv")
    _, renamed = io.relabel_recording(odd, "push", tmp_path)
    assert renamed.name.startswith("push-") and renamed.suffix == ".csv" and not odd.exists()


def test_delete_removes_that_recording_only(tmp_path):
    keep = io.save_recording(make_recording(), tmp_path / "circle-20260101-120000-000.csv")
    gone = io.save_recording(make_recording(seed=2), tmp_path / "circle-20260101-120000-001.csv")
    assert io.delete_recording(gone, tmp_path) == gone.resolve()
    assert [p.name for p in tmp_path.iterdir()] == [keep.name]
    with pytest.raises(ValueError, match="not a file of the folder"):
        io.delete_recording(keep, tmp_path / "other")
    assert keep.exists()
