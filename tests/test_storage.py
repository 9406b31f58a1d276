"""workbench.storage: the label rule, output checks, atomic writes, limited reads."""

from __future__ import annotations

import os
import stat

import pytest

from workbench import storage
from workbench.storage import (
    LabelError, OutputPathError, atomic_output, atomic_write, check_label, check_output,
    load_json_text, new_recording_path,
)


@pytest.mark.parametrize("label", ["circle", "swipe_right", "down-then-left", "v1.2", "Kreis",
                                   "my push", "7", "x" * storage.MAX_LABEL_LENGTH])
def test_good_labels_pass(label):
    assert check_label(label) == label


@pytest.mark.parametrize("label", ["", ".", "..", "../../x", "/etc/passwd", "a/b", "a\\b",
                                   "x" * 5000, ".hidden", "-o", " lead", "trail ", "nul\x00",
                                   "tab\t", "new\nline", 3, None])
def test_bad_labels_are_refused_with_the_rule(label):
    with pytest.raises(LabelError) as caught:
        check_label(label, "--label")
    message = str(caught.value)
    assert message.startswith("--label: label") and "letters, digits" in message
    assert len(message) < 300  # a 5000-character label is quoted as a short excerpt
    assert "\x00" not in message and "\n" not in message


def test_excerpt_is_short_and_escaped():
    shown = storage.excerpt("a\x00b" * 10_000)
    assert len(shown) < 200 and "\\x00" in shown and "\x00" not in shown and shown.endswith("...")


def test_new_recording_path_stays_inside_and_never_replaces(tmp_path):
    first = new_recording_path(tmp_path, "circle", 0, stamp="20260101-000000")
    assert first == tmp_path / "circle-20260101-000000-000.csv"
    first.write_text("x")
    second = new_recording_path(tmp_path, "circle", 0, stamp="20260101-000000")
    assert second.name == "circle-20260101-000000-001.csv"
    with pytest.raises(LabelError):
        new_recording_path(tmp_path, "../../outside", 0)
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.name]


def test_check_output_refuses_non_regular_targets(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(OutputPathError, match="not a regular file"):
        check_output(fifo)
    with pytest.raises(OutputPathError, match="not a regular file"):
        check_output("/dev/null")
    with pytest.raises(OutputPathError, match="is a directory"):
        check_output(tmp_path)
    existing = tmp_path / "old.csv"
    existing.write_text("keep")
    check_output(existing)  # replacing is fine unless refused
    with pytest.raises(OutputPathError, match="--force"):
        check_output(existing, overwrite=False)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path):
    target = tmp_path / "model.json"
    target.write_text("the previous good file")

    class DiskFull(OSError):
        pass

    with pytest.raises(DiskFull):
        with atomic_output(target) as stream:
            stream.write(b"half a fi")
            raise DiskFull("No space left on device")
    assert target.read_text() == "the previous good file"
    assert [p.name for p in tmp_path.iterdir()] == ["model.json"]  # no temporary left


def test_atomic_write_mode_follows_the_umask_and_long_names_work(tmp_path):
    old = os.umask(0o022)
    try:
        path = atomic_write(tmp_path / "a.csv", "x")
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o644
        os.umask(0o077)
        atomic_write(path, "y")  # replacing gives the umask's mode too, not 0600 by accident
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
        os.umask(0o002)
        atomic_write(path, "z")
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o664
    finally:
        os.umask(old)
    long_name = tmp_path / ("n" * 245 + ".csv")  # 249 characters: the temporary name is short
    assert atomic_write(long_name, "ok").read_text() == "ok"


def test_load_json_text_limits_depth_and_refuses_non_finite():
    assert load_json_text('{"a": [1, 2, {"b": null}]}') == {"a": [1, 2, {"b": None}]}
    with pytest.raises(ValueError, match="nested"):
        load_json_text("[" * 100_000 + "]" * 100_000)  # no RecursionError
    with pytest.raises(ValueError, match="nested 40 levels"):
        load_json_text("[" * 40 + "]" * 40)
    for text in ('{"rate": NaN}', '{"rate": Infinity}', '{"rate": 1e999}'):
        with pytest.raises(ValueError):
            load_json_text(text)


def test_read_limited_refuses_big_and_special_files(tmp_path):
    big = tmp_path / "big"
    big.write_bytes(b"x" * 101)
    with pytest.raises(ValueError, match="at most 100 bytes"):
        storage.read_limited(big, 100)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)  # no writer: a plain open() would wait for one forever
    with pytest.raises(ValueError, match="not a regular file"):
        storage.read_limited(fifo, 100)
    with pytest.raises(ValueError, match="not a regular file"):
        storage.read_limited("/dev/zero", 100)


def test_set_aside_renames_and_numbers(tmp_path):
    bad = tmp_path / "recognizer.npz"
    bad.write_text("junk")
    assert storage.set_aside(bad) == tmp_path / "recognizer.npz.damaged"
    bad.write_text("junk again")
    assert storage.set_aside(bad) == tmp_path / "recognizer.npz.damaged2"
    assert not bad.exists()


def test_merge_vocabularies_appends_without_changing_its_arguments():
    base, extra = {"a": [1]}, {"a": [2], "b": [3]}
    assert storage.merge_vocabularies(base, extra) == {"a": [1, 2], "b": [3]}
    assert base == {"a": [1]}


def test_replace_file_writes_the_new_file_before_removing_the_old(tmp_path):
    old = tmp_path / "circle-20260101-000000-000.csv"
    old.write_text("old")
    other = tmp_path / "push-20260101-000000-000.csv"
    other.write_text("other")
    new = storage.replace_file(tmp_path, old, tmp_path / "wave-20260101-000000-000.csv", "new")
    assert new.read_text() == "new" and not old.exists() and other.read_text() == "other"
    # Never onto an existing file, and the old one stays when that is refused.
    with pytest.raises(OutputPathError, match="already exists"):
        storage.replace_file(tmp_path, new, other, "x")
    assert new.read_text() == "new" and other.read_text() == "other"
    with pytest.raises(OutputPathError, match="must stay in"):
        storage.replace_file(tmp_path, new, tmp_path.parent / "out.csv", "x")
    assert not (tmp_path.parent / "out.csv").exists()


def test_remove_file_deletes_only_a_recording_of_the_folder(tmp_path):
    folder = tmp_path / "recordings"
    folder.mkdir()
    mine = folder / "circle-20260101-000000-000.csv"
    mine.write_text("x")
    outside = tmp_path / "elsewhere.csv"
    outside.write_text("keep")
    link = folder / "link.csv"
    link.symlink_to(outside)
    (folder / "recognizer.npz").write_text("model")
    (folder / "sub.csv").mkdir()
    for path, reason in [(outside, "not a file of the folder"), (link, "not a regular file"),
                         (folder / "recognizer.npz", "not a .csv file"), (folder / "sub.csv", "not a regular"),
                         (folder / ".." / "elsewhere.csv", "not a file of the folder"),
                         (folder / "gone.csv", "no such file")]:
        with pytest.raises(OutputPathError, match=reason):
            storage.remove_file(folder, path)
    assert storage.remove_file(folder, mine) == mine.resolve()
    assert not mine.exists()
    assert outside.read_text() == "keep" and link.is_symlink() and (folder / "recognizer.npz").exists()
