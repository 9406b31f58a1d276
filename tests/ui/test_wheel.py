"""ctrl + wheel over a 3D view: the wheel's direction and size become a camera
distance factor, and a message from the front end moves the stage's camera."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.ui.view3d import Stage
from workbench.ui.wheel import MAX_NOTCHES, WHEEL_STEP, wheel_factor


def test_one_notch_each_way_and_big_spins_are_cut():
    assert wheel_factor(100) == pytest.approx(WHEEL_STEP)        # towards the user: away
    assert wheel_factor(-100) == pytest.approx(1 / WHEEL_STEP)   # away from the user: closer
    assert wheel_factor(3, mode=1) == pytest.approx(WHEEL_STEP)  # Firefox counts lines
    assert wheel_factor(1e9) == pytest.approx(WHEEL_STEP ** MAX_NOTCHES)
    assert wheel_factor(0) == wheel_factor(float("nan")) == 1.0


def test_a_wheel_message_moves_the_camera_along_its_line_of_sight():
    stage = Stage(320, 240)
    stage.look((0.0, 1.0, 4.0), (0.0, 1.0, 0.0))
    before = np.array(stage.camera.position)
    stage.wheel._on_message(stage.wheel, {"kind": "zoom", "delta": -100, "mode": 0}, [])
    after = np.array(stage.camera.position)
    target = np.array(stage.controls.target)
    assert np.linalg.norm(after - target) == pytest.approx(np.linalg.norm(before - target) / WHEEL_STEP)
    stage.wheel._on_message(stage.wheel, {"kind": "something else"}, [])
    np.testing.assert_array_equal(np.array(stage.camera.position), after)
    assert stage.wheel in stage.zoom_buttons.children  # beside the view it zooms
