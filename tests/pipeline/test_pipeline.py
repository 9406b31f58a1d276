"""The pipeline: one final result downstream, the method vocabulary, F(t) < 0, the camera's choices."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SAMPLE_DATA
from workbench.cli import main
from workbench.pipeline import core as pipeline

CLIPS = SAMPLE_DATA / "clips"


@pytest.fixture(scope="module")
def walk():
    return pipeline.load_clip(CLIPS / "walk.bvh")


@pytest.fixture(scope="module")
def wave():
    return pipeline.load_clip(CLIPS / "wave.bvh")


def test_every_step_downstream_uses_the_ground_corrected_result(walk):
    order = pipeline.make_order("both_legs", 3.0, 1.0, 1.0)
    outcome = pipeline.run(walk, order, "paper")
    assert outcome.ground.frames_corrected > 0  # the correction changes something here
    np.testing.assert_array_equal(outcome.result.positions, outcome.ground.positions)
    assert not np.allclose(outcome.exaggerated.positions, outcome.result.positions)
    # The camera is placed on the final positions...
    again = pipeline.place_camera(outcome.result, walk, "both_legs")
    np.testing.assert_allclose(outcome.camera.position, again.position)
    # ...and the mesh deforms them.
    character = pipeline.clip_character(walk)
    final = pipeline.deform_character(character, outcome.result, walk)
    before = pipeline.deform_character(character, outcome.exaggerated, walk)
    assert not np.allclose(final.translations, before.translations)
    # The BVH export reproduces them.
    from workbench.motion.kinematics import forward_kinematics

    exported = forward_kinematics(outcome.exported)
    names = walk.motion.skeleton.names
    index = [outcome.exported.skeleton.index(n) for n in names]
    assert np.abs(exported[:, index] - outcome.result.positions).max() < 1e-6 * np.ptp(walk.positions)


def test_ground_off_keeps_the_exaggerated_result(walk):
    outcome = pipeline.run(walk, pipeline.make_order("both_legs", 3.0, 1.0, 1.0), "paper", ground=False)
    assert outcome.ground is None and outcome.result is outcome.exaggerated
    assert outcome.summary["ground"] == "off"


@pytest.mark.parametrize("method", pipeline.METHODS)
def test_one_word_per_method(wave, method):
    outcome = pipeline.run(wave, pipeline.make_order("right_arm", 2.0, 0.5, 1.0), method, camera=False)
    assert outcome.result.method == method == outcome.summary["method"]
    assert outcome.result.order.smooth == (method == "smooth")


def test_the_method_decides_not_the_order_flag(wave):
    order = pipeline.make_order("right_arm", 2.0, 0.5, 1.0, "smooth")
    assert pipeline.run(wave, order, "paper", camera=False).result.method == "paper"
    with pytest.raises(ValueError, match="unknown method 'filter'"):
        pipeline.run(wave, order, "filter")


def test_negative_factor_on_a_long_window(wave):
    """B 3.8 over 2.67 s of the wave: after its peak the paper's F falls below 0."""
    outcome = pipeline.run(wave, pipeline.make_order("right_arm", 3.8, 0.0, 2.67), "paper", camera=False)
    negative = outcome.negative
    assert negative and negative.minimum < -3
    factor = np.asarray(outcome.result.factor)
    assert not (negative.frames & ~(factor < 0).any(axis=(1, 2))).any()  # only where some F < 0
    hand = factor[:, outcome.clip.motion.skeleton.index("RightHand")]
    assert (hand < 0).any(axis=1).sum() >= 10 and negative.frames[(hand < -0.5).any(axis=1)].mean() > 0.8
    for first, stop in negative.spans:
        assert negative.frames[first:stop].all()
        assert first == 0 or not negative.frames[first - 1]
        assert stop == len(negative.frames) or not negative.frames[stop]
    start, end = negative.spans_seconds[0]
    assert 0 < start < end <= 2.67 + 1e-9  # after the peak, inside the window
    assert outcome.summary["negative_factor"]["frames"] == int(negative.frames.sum())
    # The punch's straight jab stays positive; so does the smoothed variant with B <= 2 (F >= 2 - B).
    punch = pipeline.load_clip(CLIPS / "punch.bvh")
    assert not pipeline.run(punch, pipeline.make_order("right_arm", 3.0, 1.0, 1.0), "paper", camera=False).negative
    smooth = pipeline.run(wave, pipeline.make_order("right_arm", 2.0, 0.0, 2.67), "smooth", camera=False)
    assert not smooth.negative and smooth.negative.minimum >= 0.0


def test_camera_side_and_weighting(wave):
    order = pipeline.make_order("right_arm", 3.8, 0.0, 2.67)
    facing = pipeline.run(wave, order, "paper", camera_side="facing").camera
    paper = pipeline.run(wave, order, "paper", camera_side="paper").camera
    # Same motion plane; here the two rules pick opposite sides of it.
    assert np.dot(facing.direction, paper.direction) == pytest.approx(-1.0)
    assert "the paper's side" in paper.how
    weighted = pipeline.run(wave, order, "paper", weighted=True, camera_distance=4.0).camera
    assert "size-weighted" in weighted.how
    assert weighted.distance * weighted.unit_scale == pytest.approx(4.0)
    with pytest.raises(ValueError, match="side must be one of"):
        pipeline.run(wave, order, "paper", camera_side="behind")


def test_cli_method_distance_weighted_side_and_warning(tmp_path, capsys):
    clip, out, cam = CLIPS / "wave.bvh", tmp_path / "o.bvh", tmp_path / "cam.json"
    args = ["exaggerate", str(clip), "--group", "right_arm", "--magnitude", "3.8", "--start", "0",
            "--duration", "2.67", "-o", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "warning: F(t) < 0" in text and "--method smooth" in text
    assert main(args + ["--json", "--camera", str(cam), "--distance", "5", "--weighted",
                        "--camera-side", "paper"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["negative_factor"]["frames"] > 0
    camera = json.loads(cam.read_text())
    assert camera["distance"] * camera["unit_scale"] == pytest.approx(5.0)
    assert "size-weighted" in camera["how"] and "the paper's side" in camera["how"]
    assert main(args + ["--distance", "-1"]) == 1
    assert "--distance must be positive" in capsys.readouterr().err
    for gone in (["--smooth"], ["--filter", "caf"]):
        with pytest.raises(SystemExit):
            main(args + gone)
        capsys.readouterr()


def test_exaggeration_does_not_import_later_stages():
    import subprocess
    import sys

    code = ("import sys, workbench.exaggeration.velocity, workbench.exaggeration.caf; "
            "print(sorted(m for m in sys.modules if m.startswith(('workbench.adaptation', 'workbench.mesh'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
