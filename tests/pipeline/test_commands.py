"""``workbench exaggerate`` on the sample clips, every real clip and every group, and unseen rigs."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from conftest import SAMPLE_DATA
from conftest import real_bvh_clips
from workbench.cli import main
from workbench.exaggeration.velocity import ExaggerationOrder
from workbench.pipeline.core import run
from workbench.motion.bodymap import GROUP_NAMES
from workbench.motion.bvh import format_bvh, load_bvh, parse_bvh
from workbench.motion.kinematics import forward_kinematics

CLIPS = real_bvh_clips()
_CACHE = {}


def _motion(path):
    if path not in _CACHE:
        motion = load_bvh(path)
        # Keep the long CMU clips short: the first 4 s are enough for a 1 s window.
        keep = min(motion.n_frames, int(round(4.0 / motion.frame_time)))
        _CACHE[path] = type(motion)(motion.skeleton, motion.values[:keep], motion.frame_time,
                                    motion.unit_scale, motion.source, motion.metadata)
    return _CACHE[path]


def check_outcome(outcome, order, ground=True):
    result, motion = outcome.result, outcome.motion
    first, stop = result.window
    height = motion.metadata["height_units"]
    # The exported clip reproduces the final positions.
    again = parse_bvh(format_bvh(outcome.exported))
    names = motion.skeleton.names
    back = forward_kinematics(again)[:, [again.skeleton.index(n) for n in names]]
    assert np.abs(back - result.positions).max() < 1e-4 * height
    summary = outcome.summary
    assert summary["frames_changed"] == result.frames_changed
    assert summary["group"] == order.group
    json.dumps(summary, default=float)
    if ground and outcome.ground is not None:
        heights = (result.positions[..., 1] - outcome.ground.ground) * motion.unit_scale
        helpers = list(outcome.ground.helpers)
        heights[:, helpers] = 0.0
        assert heights.min() > -1e-3  # nothing under the ground (1 mm)
    else:
        before, after = result.original, result.positions
        np.testing.assert_array_equal(after[:first], before[:first])
        np.testing.assert_array_equal(after[stop:], before[stop:])
    if outcome.camera is not None:
        assert np.isclose(np.linalg.norm(outcome.camera.direction), 1.0)


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_every_real_clip_every_group(path):
    motion = _motion(path)
    for index, group in enumerate(GROUP_NAMES):
        order = ExaggerationOrder(group, 3.0, 1.0, 0.6)
        outcome = run(motion, order, "caf" if index == 7 else ("smooth" if index % 2 else "paper"))
        check_outcome(outcome, order)


@pytest.mark.parametrize("style", ["mixamo", "motionbuilder", "opaque"])
def test_rigs_never_seen(style):
    from motion.rigs import rig_bvh

    motion = parse_bvh(rig_bvh(style, n_frames=45), source=f"{style}.bvh")
    for group in ("left_arm", "right_leg", "upper_body"):
        order = ExaggerationOrder(group, 2.5, 0.2, 1.0)
        outcome = run(motion, order, ground=False)
        check_outcome(outcome, order, ground=False)
        assert outcome.result.frames_changed > 0


def test_cli_end_to_end(tmp_path, capsys):
    clip = SAMPLE_DATA / "clips" / "punch.bvh"
    out, cam = tmp_path / "out.bvh", tmp_path / "cam.json"
    code = main(["exaggerate", str(clip), "--group", "right_arm", "--magnitude", "3", "--start", "1",
                 "--duration", "1", "-o", str(out), "--camera", str(cam), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames_changed"] > 0 and summary["largest_stretch"]["ratio"] > 1.1
    assert "penetrations_fixed" in summary and isinstance(summary["fallbacks"], int)
    camera = json.loads(cam.read_text())
    assert set(camera) >= {"position", "target", "up", "fov_deg"}
    assert load_bvh(out).n_frames == load_bvh(clip).n_frames
    # Text output, the smooth variant, the filter, and no ground constraint.
    for extra in (["--method", "smooth"], ["--method", "caf"], ["--no-ground"]):
        assert main(["exaggerate", str(clip), "--group", "right_arm", "--magnitude", "2", "--start", "0.5",
                     "--duration", "1.5", "-o", str(out), *extra]) == 0
        assert "frames changed" in capsys.readouterr().out


def test_cli_glb(tmp_path, capsys):
    out, glb = tmp_path / "out.bvh", tmp_path / "out.glb"
    assert main(["exaggerate", str(SAMPLE_DATA / "clips" / "kick.bvh"), "--group", "right_leg",
                 "--magnitude", "3", "--start", "1", "--duration", "1", "-o", str(out), "--glb", str(glb),
                 "--expansion", "2.0", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["glb_file"] == str(glb) and glb.read_bytes()[:4] == b"glTF"


def test_cli_errors(tmp_path, capsys):
    clip = str(SAMPLE_DATA / "clips" / "wave.bvh")
    out = str(tmp_path / "o.bvh")
    assert main(["exaggerate", clip, "--group", "right_arm", "-o", out]) == 1
    assert "give --magnitude, --duration" in capsys.readouterr().err
    assert main(["exaggerate", clip, "--group", "right_arm", "--magnitude", "2", "--duration", "1",
                 "--start", "60", "-o", out]) == 1
    assert "frame(s)" in capsys.readouterr().err
    assert main(["exaggerate", str(tmp_path / "missing.bvh"), "--group", "head", "--magnitude", "2",
                 "--duration", "1", "-o", out]) == 1
    assert "missing.bvh" in capsys.readouterr().err
    bad = tmp_path / "bad.bvh"
    bad.write_text((SAMPLE_DATA / "clips" / "wave.bvh").read_text().replace("Frames: 108", "Frames: 200"))
    assert main(["exaggerate", str(bad), "--group", "head", "--magnitude", "2", "--duration", "1", "-o", out]) == 1
    assert "bad.bvh, line" in capsys.readouterr().err
    assert main(["exaggerate", clip, "--gesture", "g.csv", "--group", "head", "-o", out]) == 1
    assert "leave out --group" in capsys.readouterr().err


def test_cli_gesture(tmp_path, capsys):
    """--gesture: the recording is recognized with the saved model and measured for the order."""
    recording = sorted((SAMPLE_DATA / "gestures").rglob("train.csv"))
    assert recording, "the bundled vocabulary has train.csv recordings"
    args = ["exaggerate", str(SAMPLE_DATA / "clips" / "walk.bvh"), "--gesture", str(recording[0]),
            "--model", str(tmp_path / "model.json"), "-o", str(tmp_path / "o.bvh"), "--json"]
    from workbench.capture.io import Vocabulary, load_vocabulary
    from workbench.recognition.recognizer import GestureRecognizer

    full = load_vocabulary(SAMPLE_DATA / "gestures", split="train")
    # Three gestures are enough here (and quick to train): the recorded one and two others.
    keep = [recording[0].parent.name] + [k for k in sorted(full) if k != recording[0].parent.name][:2]
    vocabulary = Vocabulary(full.folder if hasattr(full, "folder") else SAMPLE_DATA / "gestures",
                            [(k, full[k]) for k in keep], groups=full.groups)
    recognizer = GestureRecognizer(n_copies=3, random_state=0)
    recognizer.fit(vocabulary)
    recognizer.save(tmp_path / "model.json")
    code = main(args)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    summary = json.loads(captured.out)
    label = summary["from_gesture"]["gesture"]
    assert label == recording[0].parent.name  # its own training sample
    assert summary["group"] == vocabulary.groups[label]
    assert summary["magnitude"] == pytest.approx(summary["from_gesture"]["magnitude"])
    assert summary["duration_s"] == pytest.approx(summary["from_gesture"]["duration_s"])
    assert sys.modules["workbench.recognition.recognizer"]
    # Without a group map for the gesture, the error says what to give.
    recognizer.groups = {}
    recognizer.save(tmp_path / "model.json")
    empty = tmp_path / "vocab"
    empty.mkdir()
    assert main(args + ["--vocabulary", str(empty)]) == 1
    assert "is not mapped to a limb group" in capsys.readouterr().err
