"""The per-person protocol on small generated folders: rotation of the
training performance, rejection of a gesture left out, learning from use,
clear errors for a wrong layout; UCR protocol B rotated; uWave with --adapt."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.cli import main
from workbench.recognition import evaluate

GESTURES = ("swipe_left", "swipe_up", "circle")


@pytest.fixture(scope="module")
def people_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("people")
    written = evaluate.write_people(folder, people=[1, 2], gestures=GESTURES, sessions=2,
                                    repetitions=2)
    assert len(written) == 2 * 3 * 2 * 2
    return folder


def test_folder_layout_and_sessions(people_folder):
    gestures = evaluate.load_personal(people_folder / "person1")
    assert sorted(gestures) == sorted(GESTURES)
    assert [session for session, _ in gestures["circle"]] == [1, 1, 2, 2]
    assert all(r.label == "circle" for _, r in gestures["circle"])


def test_every_training_performance_in_turn(people_folder):
    report = evaluate.evaluate_personal(people_folder / "person1", rejection_rotations=1)
    assert report["rotations"] == 4 and report["training_performances"] == [0, 1, 2, 3]
    assert report["n_train"] == 3 and report["n_test"] == 9
    assert len(report["per_rotation"]) == 4
    spread = report["accuracy_spread"]
    assert spread["min"] <= report["accuracy"] <= spread["max"]
    assert report["accuracy"] == pytest.approx(np.mean([r["accuracy"] for r in report["per_rotation"]]))
    # accepted and right can only be lower than the best label's accuracy
    assert report["accepted_accuracy"] <= report["accuracy"]
    assert set(report["dtw"]) == set(evaluate.DTW_VARIANTS)
    assert report["dtw_accuracy"] == max(v["mean"] for v in report["dtw"].values())
    rejection = report["rejection"]
    assert rejection["runs"] == 3 and 0 <= rejection["left_out_rejected"] <= 1
    assert 0 <= rejection["known_rejected"] <= 1
    two = evaluate.evaluate_personal(people_folder / "person1", k=2, rotations=2, rejection=False)
    assert two["n_train"] == 6 and two["n_test"] == 6 and two["rotations"] == 2
    with pytest.raises(ValueError, match="k must be between 1 and 3"):
        evaluate.evaluate_personal(people_folder / "person1", k=4)


def test_learning_from_use_in_session_order(people_folder):
    report = evaluate.evaluate_personal(people_folder / "person2", adapt=True)
    assert report["adapt"] and report["n_test"] == 9
    assert set(report["per_session"]) == {"1", "2"}
    assert report["per_session"]["1"]["n_test"] == 3 and report["per_session"]["2"]["n_test"] == 6
    # every scored performance was adapted: the templates grew up to the bound
    assert report["templates"] == {g: 4 for g in GESTURES}


def test_several_people_and_the_command(people_folder, capsys):
    summary = evaluate.evaluate_people(people_folder, rotations=1, rejection=False)
    assert set(summary["per_person"]) == {"person1", "person2"}
    assert summary["worst_accuracy"] <= summary["accuracy"]
    code = main(["evaluate", "personal", "--path", str(people_folder / "person1"),
                 "--rotations", "2", "--rejection-rotations", "1", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["rotations"] == 2 and "accepted_accuracy" in report
    assert "left_out_rejected" in report["rejection"]


def test_wrong_layouts_fail_clearly(tmp_path, people_folder, capsys):
    with pytest.raises(FileNotFoundError, match="nowhere.*<label>/\\*.csv"):
        evaluate.load_personal(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="no <label>/\\*.csv"):
        evaluate.load_personal(tmp_path)
    one = tmp_path / "one"
    for label in ("a", "b"):
        (one / label).mkdir(parents=True)
        source = next((people_folder / "person1" / "circle").glob("*.csv"))
        (one / label / "x.csv").write_text(source.read_text())
    with pytest.raises(ValueError, match="a, b have one recording"):
        evaluate.load_personal(one)
    code = main(["evaluate", "personal", "--path", str(tmp_path / "nowhere")])
    assert code == 1 and "nowhere" in capsys.readouterr().err
    with pytest.raises(ValueError, match="is this the uWave gesture library"):
        evaluate.load_uwave(people_folder)


def test_ucr_protocol_b_rotates_every_train_row(tmp_path):
    from tests.recognition.test_evaluate import _write_ucr

    _write_ucr(tmp_path, np.random.default_rng(3), n_per_class=3)
    report = evaluate.evaluate_ucr(tmp_path, "X", "B")
    assert report["rotations"] == 3 and report["rows"] == [0, 1, 2] and report["n_train"] == 2
    assert report["accuracy"] == 1.0 and report["accepted_accuracy"] <= 1.0
    assert evaluate.evaluate_ucr(tmp_path, "X", "B", rotations=2)["rows"] == [0, 2]


def test_uwave_with_learning_from_use(tmp_path):
    from tests.recognition.test_evaluate import _write_uwave

    _write_uwave(tmp_path, np.random.default_rng(1), users=(1,), days=(1, 2))
    report = evaluate.evaluate_uwave(tmp_path, adapt=True)
    user = report["per_user"]["1"]
    assert set(user["per_session"]) == {"1", "2"} and user["n_test"] == 3 * 4 - 3
    assert report["accuracy"] >= 0.9 and report["worst_user"] == report["accuracy"]
    plain = evaluate.evaluate_uwave(tmp_path)
    assert plain["accepted_accuracy"] <= plain["accuracy"]
