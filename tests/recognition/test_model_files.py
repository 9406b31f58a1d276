"""Recogniser files: every damaged or hostile kind ends in one clear line
naming the file and the field; saves are atomic; --json output is strict."""

from __future__ import annotations

import io
import json
import os
import stat
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from conftest import PROJECT_ROOT
from workbench.capture import simulated
from workbench.recognition.model_files import (FORMAT_VERSION, LIMITS, ModelFileError,
                                               read_model_file)
from workbench.recognition.recognizer import UNKNOWN, GestureRecognizer


@pytest.fixture(scope="module")
def trained():
    names = ("swipe_left", "push")
    return GestureRecognizer().fit({n: [simulated.simulate_gesture(n, seed=1)] for n in names})


@pytest.fixture(scope="module")
def saved(trained, tmp_path_factory):
    folder = tmp_path_factory.mktemp("models")
    return {"json": trained.save(folder / "model.json"), "npz": trained.save(folder / "model.npz")}


def _state(saved):
    return json.loads(saved["json"].read_text())


def _write(tmp_path, name, state):
    path = tmp_path / name
    path.write_text(json.dumps(state))
    return path


def _first_template(state):
    label = state["labels"][0]
    return state["templates"][label][0]["parameters"]


def _refused(path, *fragments):
    with pytest.raises(ModelFileError) as caught:
        GestureRecognizer.load(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(str(path))
    for fragment in fragments:
        assert fragment in message
    return message


@pytest.mark.parametrize("field, value, fragment", [
    ("groups", ["a", "b"], "groups: must be an object, got list"),
    ("labels", "swipe_left", "labels: must be a list"),
    ("thresholds", {"push": float("nan"), "swipe_left": 1.0}, "NaN"),
    ("random_state", True, "random_state: must be an integer"),
    ("settings", {"n_frames": 10**12}, "settings.n_frames"),
])
def test_wrong_types_name_the_field(saved, tmp_path, field, value, fragment):
    state = _state(saved)
    state[field] = value
    _refused(_write(tmp_path, "bad.json", state), fragment)


@pytest.mark.parametrize("change, fragment", [
    (lambda p: p["covars"]["__array__"][0][0].__setitem__(0, -1.0), "variances must be positive"),
    (lambda p: p["covars"]["__array__"][0][0].__setitem__(0, 0.0), "variances must be positive"),
    (lambda p: p["transmat"]["__array__"][0].__setitem__(0, 5.0), "sum to 1"),
    (lambda p: p["weights"]["__array__"][0].__setitem__(0, -0.5), "non-negative"),
    (lambda p: p["means"].__setitem__("shape", [10**6, 10**6, 6]), "more than"),
    (lambda p: p["means"].__setitem__("shape", [2, 1, 6]), "declares"),
    (lambda p: p["startprob"].__setitem__("dtype", "object"), "unsupported array type"),
])
def test_bad_numbers_and_shapes_are_refused(saved, tmp_path, change, fragment):
    state = _state(saved)
    change(_first_template(state))
    _refused(_write(tmp_path, "bad.json", state), "parameters", fragment)


def test_nan_in_json_and_deep_nesting(saved, tmp_path):
    text = saved["json"].read_text().replace(f'"version": {FORMAT_VERSION}', '"version": NaN', 1)
    nan = tmp_path / "nan.json"
    nan.write_text(text)
    _refused(nan, "NaN")
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    _refused(deep, "nested deeper")
    shallow_enough_for_json = tmp_path / "deep2.json"
    shallow_enough_for_json.write_text('{"a":' * 200 + "1" + "}" * 200)
    _refused(shallow_enough_for_json, "nested deeper")


def test_full_covariance_must_be_positive_definite(tmp_path):
    vocabulary = {n: [simulated.simulate_gesture(n, seed=1)] for n in ("push", "pull")}
    recognizer = GestureRecognizer.from_recipe("paper", n_copies=3).fit(vocabulary)
    state = json.loads(recognizer.save(tmp_path / "paper.json").read_text())
    covars = _first_template(state)["covars"]["__array__"]
    covars[0][0] = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    _refused(_write(tmp_path, "bad.json", state), "positive definite")


def test_plain_npy_and_non_zip_files(tmp_path):
    plain = tmp_path / "model.npz"
    with plain.open("wb") as handle:
        np.save(handle, np.zeros(3))
    _refused(plain, "plain .npy")
    text = tmp_path / "text.npz"
    text.write_text("hello")
    _refused(text, "not an NPZ archive")


def _npy_bytes(array=None, *, header_shape=None):
    """A .npy member; with header_shape only its header (a declared shape, no data)."""
    buffer = io.BytesIO()
    if header_shape is None:
        np.lib.format.write_array(buffer, array, allow_pickle=False)
    else:
        np.lib.format.write_array_header_1_0(
            buffer, {"descr": "<f8", "fortran_order": False, "shape": header_shape})
    return buffer.getvalue()


def _rewrite_npz(source, target, replace=None, extra=None):
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as new:
        for info in old.infolist():
            data = (replace or {}).get(info.filename)
            new.writestr(info.filename, data if data is not None else old.read(info.filename))
        for name, data in (extra or {}).items():
            new.writestr(name, data)
    return target


def test_unreferenced_npz_entries_are_never_inflated(saved, tmp_path):
    bomb = tmp_path / "bomb.npz"
    # 200 MB of zeros that compress to about 200 kB, under a name the header never uses.
    with zipfile.ZipFile(_rewrite_npz(saved["npz"], bomb), "a", zipfile.ZIP_DEFLATED) as archive:
        with archive.open("unused.npy", "w", force_zip64=True) as handle:
            handle.write(_npy_bytes(header_shape=(25_000_000,)))
            chunk = bytes(2**20)
            for _ in range(200):
                handle.write(chunk)
    assert bomb.stat().st_size < 2 * 2**20
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (2**29, 2**29)); "
            "from workbench.recognition.model_files import read_model_file; "
            "read_model_file(sys.argv[1]); print('read')")
    # 512 MB of address space is enough to read the model, not to inflate the entry.
    result = subprocess.run([sys.executable, "-c", code, str(bomb)], capture_output=True,
                            text=True, cwd=PROJECT_ROOT, timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "read", result.stderr[-500:]


def test_declared_shapes_are_checked_before_reading(saved, tmp_path):
    header = json.loads(str(np.load(saved["npz"])["header"]))
    name = header["pipeline"]["components"]["__npz__"] + ".npy"
    huge = _rewrite_npz(saved["npz"], tmp_path / "huge.npz",
                        replace={name: _npy_bytes(header_shape=(2**40, 6))})
    _refused(huge, "pipeline.components", "more than")
    short = _rewrite_npz(saved["npz"], tmp_path / "short.npz",
                         replace={name: _npy_bytes(header_shape=(10, 6))})
    _refused(short, "shorter than its declared shape")
    pickled = io.BytesIO()
    np.lib.format.write_array(pickled, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    objects = _rewrite_npz(saved["npz"], tmp_path / "objects.npz",
                           replace={name: pickled.getvalue()})
    _refused(objects, "only float64/int64")


def test_round_trip_still_reads_both_formats(saved, trained):
    for path in saved.values():
        state = read_model_file(path)
        assert state["labels"] == trained.labels_
        assert GestureRecognizer.load(path).thresholds_ == trained.thresholds_


def test_saves_are_atomic_and_keep_the_umask_mode(trained, tmp_path, monkeypatch):
    path = trained.save(tmp_path / "model.json")
    before = path.read_bytes()
    old = os.umask(0o022)
    try:
        fresh = trained.save(tmp_path / "fresh.npz")
    finally:
        os.umask(old)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o644
    import workbench.recognition.model_files as model_files

    def failing_dumps(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(model_files.json, "dumps", failing_dumps)
    with pytest.raises(OSError):
        trained.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fresh.npz", "model.json"]
    long_name = tmp_path / ("m" * 245 + ".json")
    monkeypatch.undo()
    assert trained.save(long_name).exists()


def test_saving_refuses_non_finite_numbers(trained, tmp_path):
    broken = GestureRecognizer.load(trained.save(tmp_path / "model.json"))
    broken.thresholds_[broken.labels_[0]] = float("nan")
    with pytest.raises(ValueError):
        broken.save(tmp_path / "nan.json")
    assert not (tmp_path / "nan.json").exists()


def test_a_motionless_recording_is_unknown(trained):
    still = np.tile([0.1, -0.2, 1.0], (120, 1))
    prediction = trained.predict(still)
    assert prediction.label == UNKNOWN and not prediction.accepted
    moving = simulated.simulate_gesture("push", seed=1)
    assert trained.predict(moving).label == "push"


def test_recognize_json_is_strict_and_errors_are_one_line(saved, tmp_path):
    from workbench.capture.io import save_recording

    gesture = save_recording(simulated.simulate_gesture("push", seed=3), tmp_path / "g.csv")
    result = subprocess.run([sys.executable, "-m", "workbench", "recognize", str(saved["npz"]),
                             str(gesture), "--json"], capture_output=True, text=True,
                            cwd=PROJECT_ROOT, timeout=120)
    assert result.returncode == 0, result.stderr
    json.loads(result.stdout, parse_constant=lambda name: pytest.fail(f"{name} in --json"))
    bad = tmp_path / "bad.json"
    state = _state(saved)
    state["groups"] = ["not", "a", "map"]
    bad.write_text(json.dumps(state))
    result = subprocess.run([sys.executable, "-m", "workbench", "recognize", str(bad),
                             str(gesture)], capture_output=True, text=True, cwd=PROJECT_ROOT,
                            timeout=120)
    assert result.returncode == 1
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert str(bad) in result.stderr and "groups" in result.stderr


def test_limits_are_documented():
    text = (PROJECT_ROOT / "docs" / "limits.md").read_text()
    section = text[text.index("## Model files"):]
    for name in LIMITS:
        assert f"`{name}`" in section, name


def test_settings_must_be_complete_and_agree_with_the_pipeline(saved, tmp_path):
    state = _state(saved)
    del state["settings"]["n_frames"]
    _refused(_write(tmp_path, "bad.json", state), "settings: missing field 'n_frames'")
    state = _state(saved)
    state["settings"]["n_frames"] = (state["pipeline"]["n_frames"] or 40) + 1
    _refused(_write(tmp_path, "bad.json", state), "settings.n_frames")
