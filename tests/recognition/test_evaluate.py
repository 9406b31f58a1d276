"""Evaluation loaders, reports and the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import SAMPLE_DATA
from workbench.cli import main
from workbench.recognition import evaluate


def test_classification_report():
    report = evaluate.classification_report(["a", "a", "b", "c"], ["a", "b", "b", "c"],
                                            ["a", "b", "c"], ["a", "a", "a", "c"],
                                            rejected=[False, True, False, False])
    assert report["accuracy"] == 0.75 and report["dtw_accuracy"] == 0.75
    assert report["dtw_per_class"] == {"a": 1.0, "b": 0.0, "c": 1.0}
    assert report["per_class"] == {"a": 0.5, "b": 1.0, "c": 1.0}
    assert report["confusion"] == [[1, 1, 0], [0, 1, 0], [0, 0, 1]]
    assert report["rejected"] == 0.25


def _write_ucr(folder, rng, n_per_class=4):
    """A small UCR-style set: two classes (a rise, a dip), NaN padding."""
    for axis in "XYZ":
        (folder / axis).mkdir(parents=True)
        for split in ("TRAIN", "TEST"):
            lines = []
            for label, sign in ((1, 1.0), (2, -1.0)):
                for _ in range(n_per_class):
                    n = int(rng.integers(20, 40))
                    values = sign * np.sin(np.linspace(0, np.pi, n)) + 0.05 * rng.normal(size=n)
                    padded = list(values) + [np.nan] * (45 - n)
                    lines.append("\t".join([str(label)] + [f"{v:.4f}" if np.isfinite(v) else "NaN"
                                                           for v in padded]))
            (folder / axis / f"{split}.tsv").write_text("\n".join(lines) + "\n")


def test_ucr_loader_and_protocols(tmp_path):
    _write_ucr(tmp_path, np.random.default_rng(0))
    sequences, labels = evaluate.load_ucr(tmp_path, "x", "TRAIN")
    assert len(sequences) == 8 and labels[:4] == ["1"] * 4
    assert all(s.ndim == 2 and s.shape[1] == 1 and np.all(np.isfinite(s)) for s in sequences)
    for protocol in ("A", "B"):
        report = evaluate.evaluate_ucr(tmp_path, "Y", protocol)
        assert report["accuracy"] == 1.0 and report["dtw_accuracy"] == 1.0
        assert report["n_train"] == (8 if protocol == "A" else 2)
        assert set(report) >= {"accuracy", "accepted_accuracy", "dtw_accuracy", "dtw", "config"}
        if protocol == "A":
            assert set(report) >= {"per_class", "confusion"}
        else:
            assert report["rotations"] == 4 and report["rows"] == [0, 1, 2, 3]
    bad = tmp_path / "X" / "TEST.tsv"
    bad.write_text("1\t0.5\t0.2\nx\t0.1\n")
    with pytest.raises(ValueError, match=r"TEST.tsv, line 2"):
        evaluate.load_ucr(tmp_path, "X", "TEST")
    with pytest.raises(FileNotFoundError, match="wiimote-ucr"):
        evaluate.load_ucr(tmp_path / "nope", "X", "TRAIN")


def _write_uwave(folder, rng, users=(1, 2), days=(1, 2), gestures=(1, 2, 3), repetitions=(1, 2)):
    """The uWave raw layout: 'U<user> (<day>)/..._Template_Acceleration<g>-<r>.txt'."""
    shapes = {1: lambda t: np.stack([t, 0 * t, 0 * t], 1),
              2: lambda t: np.stack([0 * t, np.sin(2 * np.pi * t), 0 * t], 1),
              3: lambda t: np.stack([0 * t, 0 * t, -t], 1)}
    for user in users:
        for day in days:
            sub = folder / f"U{user} ({day})"
            sub.mkdir(parents=True)
            for g in gestures:
                for r in repetitions:
                    n = int(rng.integers(30, 50))
                    data = shapes[g](np.linspace(0, 1, n)) + 0.03 * rng.normal(size=(n, 3))
                    text = "\n".join(" ".join(f"{v:.5f}" for v in row) for row in data)
                    (sub / f"A_Template_Acceleration{g}-{r}.txt").write_text(text + "\n")


def test_uwave_loader_and_evaluation(tmp_path):
    _write_uwave(tmp_path, np.random.default_rng(1))
    users = evaluate.load_uwave(tmp_path)
    assert sorted(users) == [1, 2] and len(users[1]) == 12
    day, gesture, repetition, data = users[1][0]
    assert (day, data.shape[1]) == (1, 3) and gesture in (1, 2, 3) and repetition in (1, 2)
    report = evaluate.evaluate_uwave(tmp_path)
    assert set(report["per_user"]) == {"1", "2"}
    assert all(u["n_test"] == 9 for u in report["per_user"].values())
    assert report["accuracy"] >= 0.9 and "dtw_accuracy" in report and report["confusion"]
    with pytest.raises(FileNotFoundError, match="U1 \\(1\\)"):
        evaluate.load_uwave(tmp_path / "missing")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="uWave"):
        evaluate.load_uwave(empty)
    (tmp_path / "U1 (1)" / "A_Template_Acceleration1-1.txt").write_text("1 2\n")
    with pytest.raises(ValueError, match="Acceleration1-1.txt, line 1: expected 3 columns"):
        evaluate.load_uwave(tmp_path)


def test_snr_sweep_on_the_simulated_remote():
    report = evaluate.snr_sweep(snrs=(2, 8), kinds=("gaussian", "uniform"), scales=(0.5, 2.0),
                                recipe="default", source="simulated")
    assert [(r["noise"], r["snr"]) for r in report["sweep"]] == [
        ("gaussian", 2.0), ("gaussian", 8.0), ("uniform", 2.0), ("uniform", 8.0)]
    assert [r["scale"] for r in report["magnitude"]] == [0.5, 2.0]
    assert report["best"]["accuracy"] == max(r["accuracy"] for r in report["sweep"])
    assert report["accuracy"] >= 0.8


def test_sample_vocabulary():
    folder = SAMPLE_DATA / "gestures"
    report = evaluate.evaluate_sample(folder)
    assert report["accuracy"] >= 0.8 and report["n_test"] >= 10


@pytest.mark.shared_data
def test_real_wii_remote_subset(ucr_wiimote_dir):
    """Four direction gestures of the real UCR X axis (protocol A restricted to
    classes 3-6: right, left, up, down; 10 training rows each): the recogniser is not worse than DTW
    on the same rows by more than a few points, and far above chance."""
    train_x, train_y = evaluate.load_ucr(ucr_wiimote_dir, "X", "TRAIN")
    test_x, test_y = evaluate.load_ucr(ucr_wiimote_dir, "X", "TEST")
    keep = {"3", "4", "5", "6"}
    train = evaluate._group([x for x, y in zip(train_x, train_y) if y in keep],
                            [y for y in train_y if y in keep])
    train = {label: items[:10] for label, items in train.items()}
    tests = [(x, y) for x, y in zip(test_x, test_y) if y in keep][:80]
    report = evaluate._fit_and_test(train, [x for x, _ in tests], [y for _, y in tests])
    assert report["accuracy"] >= 0.6
    assert report["accuracy"] >= report["dtw_accuracy"] - 0.08


def _run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_train_and_recognize_commands(tmp_path, capsys):
    folder = SAMPLE_DATA / "gestures"
    model = tmp_path / "model.json"
    code, out, _ = _run(capsys, "train", "--vocabulary", str(folder), "-o", str(model), "--json")
    assert code == 0 and json.loads(out)["model"] == str(model)
    manifest = json.loads((folder / "vocabulary.json").read_text())
    label, entry = sorted(manifest["gestures"].items())[0]
    code, out, _ = _run(capsys, "recognize", str(model), str(folder / entry["test"][0]), "--json")
    result = json.loads(out)
    assert code == 0 and set(result["log_likelihoods"]) == set(manifest["gestures"])
    assert result["best_label"] == label and result["group"] == entry["group"]


def test_evaluate_commands(tmp_path, capsys):
    _write_ucr(tmp_path / "ucr", np.random.default_rng(2))
    code, out, _ = _run(capsys, "evaluate", "ucr-wiimote", "--path", str(tmp_path / "ucr"),
                        "--axis", "Z", "--protocol", "B", "--json")
    report = json.loads(out)
    assert code == 0 and report["protocol"] == "B" and report["config"]["name"] == "default"
    code, out, err = _run(capsys, "evaluate", "uwave", "--path", str(tmp_path / "nothing"))
    assert code == 1 and "nothing" in err and len(err.strip().splitlines()) == 1
    code, out, err = _run(capsys, "evaluate", "ucr-wiimote", "--path", str(tmp_path), "--axis", "X")
    assert code == 1 and "TRAIN.tsv" in err


def test_command_config_names_are_the_recognizers():
    from workbench.recognition.commands import CONFIG_NAMES
    from workbench.recognition.recognizer import CONFIGS

    assert sorted(CONFIG_NAMES) == sorted(CONFIGS)
