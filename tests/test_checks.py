"""One rule per input: the shared checks and the stages that use them."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.checks import NotFittedError, check_positions, check_up_axis


@pytest.mark.parametrize("array, message", [
    (np.zeros((4, 3)), r"must have shape \(F, P, 3\), got \(4, 3\)"),
    (np.zeros((4, 2, 2)), r"must have shape \(F, P, 3\)"),
    (np.zeros((0, 2, 3)), "F >= 1 and P >= 1"),
])
def test_positions_shape(array, message):
    with pytest.raises(ValueError, match=message):
        check_positions(array)


def test_positions_name_the_first_bad_frame_and_the_array():
    array = np.zeros((5, 2, 3))
    array[3, 1, 2] = np.nan
    with pytest.raises(ValueError, match="original has a non-finite value at frame 3"):
        check_positions(array, "original")
    with pytest.raises(ValueError, match=r"expected \(5, 3, 3\)"):
        check_positions(np.zeros((5, 2, 3)), shape=(5, 3, 3))
    assert check_positions([[[1, 2, 3]]]).dtype == np.float64


@pytest.mark.parametrize("stage", ["velocity", "caf", "camera", "ground", "deform", "tracks"])
def test_every_stage_taking_positions_gives_the_same_error(stage):
    bad = np.zeros((6, 4, 3))
    bad[2, 0, 0] = np.inf
    from workbench.exaggeration.velocity import ExaggerationOrder

    order = ExaggerationOrder("right_arm", 2.0, 0.0, 0.1)
    calls = {
        "velocity": lambda: __import__("workbench.exaggeration.velocity", fromlist=["x"]).exaggerate(
            bad, 0.03, None, order),
        "caf": lambda: __import__("workbench.exaggeration.caf", fromlist=["x"]).cartoon_filter(
            bad, 0.03, None, order),
        "camera": lambda: __import__("workbench.adaptation.camera", fromlist=["x"]).auto_camera(
            bad, 0.03, [0, 1, 2]),
        "ground": lambda: __import__("workbench.adaptation.ground", fromlist=["x"]).apply_ground_constraint(
            bad, None, [(2, 3)], [-1, 0, 1, 2], frame_time=0.03),
        "deform": lambda: __import__("workbench.mesh.deform", fromlist=["x"]).segment_frames(None, bad),
        "tracks": lambda: __import__("workbench.ui.tracks", fromlist=["x"]).skeleton_tracks(
            bad, 0.03, [-1, 0, 1, 2]),
    }
    with pytest.raises(ValueError, match="positions has a non-finite value at frame 2"):
        calls[stage]()


def test_up_axis():
    assert check_up_axis(2) == 2
    for bad in (3, -1, True, "y"):
        with pytest.raises(ValueError, match="up_axis must be 0, 1 or 2"):
            check_up_axis(bad)


def test_not_fitted_is_a_value_error_and_an_attribute_error():
    from workbench.recognition.dtw import DTWClassifier
    from workbench.recognition.features import FeaturePipeline

    for model in (FeaturePipeline(), DTWClassifier()):
        with pytest.raises(NotFittedError, match="not fitted"):
            model.transform(np.zeros((1, 40, 3))) if hasattr(model, "transform") else model.predict(
                np.zeros((1, 40, 3)))
    assert issubclass(NotFittedError, ValueError) and issubclass(NotFittedError, AttributeError)
