"""Where Workbench() saves recordings when no folder is given: a user data folder
(overridable by WORKBENCH_RECORDINGS), never the directory the notebook runs in."""

from __future__ import annotations

from pathlib import Path

from workbench.ui.app import Workbench


def _record_once(bench):
    record = bench.panel("record")
    record.source.value = "simulated"
    record.gesture.value = "push"
    record.record_button.value = True
    record.capture_thread.join(timeout=20)
    assert record.last_error is None
    return Path(record.last_path)


def test_default_is_the_user_data_folder_not_the_current_directory(tmp_path, monkeypatch):
    cwd, data = tmp_path / "checkout" / "notebooks", tmp_path / "data"
    cwd.mkdir(parents=True)
    monkeypatch.chdir(cwd)
    monkeypatch.delenv("WORKBENCH_RECORDINGS", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(data))
    bench = Workbench(realtime=False)
    expected = (data / "cartoon-motion-workbench" / "recordings").resolve()
    assert Path(bench.state.recordings_dir) == expected
    saved = _record_once(bench)
    assert saved.parent == expected
    camera = bench.panel("camera")
    assert Path(camera.folder.value) == expected.parent / "exports"  # exports beside them
    assert not any(cwd.rglob("*"))  # nothing written where the notebook runs
    again = Workbench(realtime=False)  # a kernel restart gets it back
    assert len(again.state.recordings) == 1


def test_home_fallback_and_the_environment_override(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("WORKBENCH_RECORDINGS", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", "")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    bench = Workbench(realtime=False)
    assert Path(bench.state.recordings_dir) == (
        tmp_path / "home" / ".local" / "share" / "cartoon-motion-workbench" / "recordings").resolve()
    monkeypatch.setenv("WORKBENCH_RECORDINGS", str(tmp_path / "mine"))
    bench = Workbench(realtime=False)
    assert Path(bench.state.recordings_dir) == (tmp_path / "mine").resolve()
    assert _record_once(bench).parent == (tmp_path / "mine").resolve()
    explicit = Workbench(recordings_dir=tmp_path / "given", realtime=False)  # an argument wins
    assert Path(explicit.state.recordings_dir) == (tmp_path / "given").resolve()
