"""sample_data/gestures: complete, loadable, mapped to limb groups, regenerable byte for byte."""

from __future__ import annotations

import json

from tests.conftest import SAMPLE_DATA
from workbench.capture import sample_data
from workbench.capture.io import load_vocabulary
from workbench.capture.measure import measure
from workbench.capture.simulated import GESTURES
from workbench.motion.bodymap import GROUP_NAMES

FOLDER = SAMPLE_DATA / "gestures"


def test_regenerating_gives_the_same_bytes(tmp_path):
    written = sample_data.write_sample_data(tmp_path)
    made = {path.relative_to(tmp_path).as_posix() for path in written}
    bundled = {path.relative_to(FOLDER).as_posix() for path in FOLDER.rglob("*") if path.is_file()}
    assert made == bundled
    for relative in sorted(made):
        assert (tmp_path / relative).read_bytes() == (FOLDER / relative).read_bytes(), relative


def test_vocabulary_split_and_groups():
    manifest = json.loads((FOLDER / "vocabulary.json").read_text(encoding="utf-8"))
    assert sorted(manifest["gestures"]) == sorted(GESTURES) and len(GESTURES) >= 8
    train = load_vocabulary(FOLDER, split="train")
    test = load_vocabulary(FOLDER, split="test")
    assert {label: len(items) for label, items in train.items()} == {g: 1 for g in GESTURES}
    assert all(len(test[g]) >= 3 for g in GESTURES)
    assert set(train.groups.values()) <= set(GROUP_NAMES)
    assert train.groups["swipe_right"] == "right_arm" and train.groups["swipe_left"] == "left_arm"
    # Every group of the body map is reachable by some gesture.
    assert set(train.groups.values()) == set(GROUP_NAMES)
    everything = load_vocabulary(FOLDER)
    assert sum(map(len, everything.values())) == sum(map(len, train.values())) + sum(
        map(len, test.values()))


def test_test_repetitions_vary_in_speed_size_and_tilt():
    test = load_vocabulary(FOLDER, split="test")
    for label, recordings in test.items():
        meta = [r.metadata for r in recordings]
        assert len({m["speed"] for m in meta}) > 1 and len({m["size"] for m in meta}) > 1
        assert any(m["tilt_deg"] != 0 for m in meta), label
        # The hand moves for visibly different times; the orders (B held, which
        # adds the time around the movement) differ too.
        moving = [m["duration_s"] for m in meta]
        assert max(moving) > 1.4 * min(moving), label
        assert len({measure(r).duration_s for r in recordings}) > 1, label


def test_small_enough_to_bundle():
    size = sum(path.stat().st_size for path in FOLDER.rglob("*") if path.is_file())
    assert size < 400 * 1024


def test_main_reports(tmp_path, capsys):
    assert sample_data.main([str(tmp_path / "out")]) == 0
    assert "wrote" in capsys.readouterr().out
    assert sorted(sample_data.DEFAULT_GROUPS) == sorted(GESTURES)
