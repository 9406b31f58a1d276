"""Framing: every camera keeps every joint of every frame of the window in its picture."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SAMPLE_DATA, real_bvh_clips
from workbench.adaptation.camera import auto_camera, classic_views, frame_points, framed, project
from workbench.motion.bodymap import body_map
from workbench.motion.bvh import load_bvh
from workbench.motion.kinematics import forward_kinematics

ASPECTS = (640 / 480, 360 / 270, 0.75)


def _inside(placement, points, aspect):
    ndc = project(placement, points, aspect)
    return bool(np.all(ndc[..., 2] > 0) and np.all(np.abs(ndc[..., :2]) <= 1.0 + 1e-9)), ndc


def test_frame_points_touches_an_edge_and_keeps_the_direction():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(200, 3)) * [0.3, 0.9, 0.2] + [1.0, 2.0, 3.0]
    for direction in ([0, 0, -1], [1, 0.2, 0.3], [0, -1, 1e-3], [-0.4, -0.8, 0.2]):
        for aspect in ASPECTS:
            camera = frame_points(points, direction, [0, 1, 0], aspect=aspect, margin=0.1)
            ok, ndc = _inside(camera, points, aspect)
            assert ok
            # as close as possible: some point is on the (margin-shrunk) edge
            assert np.abs(ndc[:, :2]).max() == pytest.approx(0.9, abs=1e-9)
            np.testing.assert_allclose(camera.direction, np.array(direction) / np.linalg.norm(direction))


def test_a_far_placement_keeps_its_distance_a_near_one_moves_back():
    points = np.array([[0.0, 0.0, 0.0], [0.0, 1.8, 0.0], [0.5, 1.0, 0.0]])
    far = frame_points(points, [0, 0, -1], [0, 1, 0], min_distance=20.0)
    assert far.distance == pytest.approx(20.0)
    near = frame_points(points, [0, 0, -1], [0, 1, 0])
    assert near.distance < 5.0 and _inside(near, points, 4 / 3)[0]


def _bundled():
    for path in sorted((SAMPLE_DATA / "clips").glob("*.bvh")):
        motion = load_bvh(path)
        positions = forward_kinematics(motion)
        yield path.stem, motion, positions, body_map(motion.skeleton, rest_positions=positions[0])


@pytest.mark.parametrize("aspect", sorted(set(ASPECTS[:2])))   # 640/480 and 360/270 are one value
def test_every_camera_frames_the_whole_bundled_character(aspect):
    checked = 0
    for name, motion, positions, bmap in _bundled():
        n = len(positions)
        for group in bmap.groups:
            for window in ((0, n), (n // 3, n // 3 + 30)):
                span = positions[window[0]:window[1]]
                # a too-short distance (the user's slider at its minimum) is lengthened
                cameras = {"auto": auto_camera(positions, motion.frame_time, bmap, group, window=window,
                                               distance=30.0)}
                cameras.update(classic_views(positions, bmap, group, window=window, distance=30.0))
                for view, camera in cameras.items():
                    shown = framed(camera, positions, window, aspect=aspect)
                    ok, ndc = _inside(shown, span, aspect)
                    assert ok, (name, group, window, view, np.abs(ndc[..., :2]).max())
                    np.testing.assert_allclose(shown.direction, camera.direction, atol=1e-12)
                    checked += 1
    assert checked >= 4 * 4 * 2 * 4


@pytest.mark.shared_data
@pytest.mark.parametrize("path", real_bvh_clips()[:6], ids=[p.name for p in real_bvh_clips()[:6]])
def test_real_clips_are_framed(path):
    motion = load_bvh(path)
    positions = forward_kinematics(motion)
    bmap = body_map(motion.skeleton)
    for group in list(bmap.groups)[:3]:
        camera = framed(auto_camera(positions, motion.frame_time, bmap, group), positions)
        assert _inside(camera, positions, 4 / 3)[0]
