"""Automatic camera: analytic cases for the paper's cross products, sign, fallback, views."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adaptation.figures import PARENTS, R_ARM, standing
from conftest import real_bvh_clips
from workbench.adaptation.camera import CameraPlacement, auto_camera, classic_views, view_terms
from workbench.motion.bodymap import BodyMap, LimbGroup, Segment

CLIPS = real_bvh_clips()
DT = 1.0 / 120.0
FRONT = np.array([0.0, 0.0, 1.0])     # the stick figure faces +Z, its left is +X
UP = np.array([0.0, 1.0, 0.0])


def _figure_map() -> BodyMap:
    segments = {"left_thigh": Segment("left_thigh", 9, 10), "right_thigh": Segment("right_thigh", 13, 14)}
    groups = {"right_arm": LimbGroup("right_arm", 6, 7, R_ARM, ("right_upper_arm", "right_forearm"),
                                     (R_ARM,))}
    return BodyMap(segments=segments, groups=groups, how="test")


def _basis(normal):
    normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(normal, helper)
    e1 /= np.linalg.norm(e1)
    return normal, e1, np.cross(normal, e1)


def _swinging_arm(normal, angles, bend=0.6):
    """The figure with its right arm (bent at the elbow) turning in the plane normal to ``normal``."""
    _, e1, e2 = _basis(normal)
    positions = standing(len(angles))
    shoulder = positions[0, 6]
    for t, a in enumerate(angles):
        d1 = np.cos(a) * e1 + np.sin(a) * e2
        d2 = np.cos(a + bend) * e1 + np.sin(a + bend) * e2
        positions[t, 7] = shoulder + 0.3 * d1
        positions[t, 8] = positions[t, 7] + 0.3 * d2
    return positions


NORMALS = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0.3, -0.5, 0.8), (-0.7, 0.2, 0.1)]


@pytest.mark.parametrize("normal", NORMALS)
@pytest.mark.parametrize("weighted", [False, True])
def test_arm_turning_in_one_plane_is_seen_perpendicular_to_it(normal, weighted):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    positions = _swinging_arm(n, np.linspace(0.0, 2.0, 60))
    camera = auto_camera(positions, DT, _figure_map(), "right_arm", weighted=weighted)
    assert abs(np.dot(camera.direction, n)) == pytest.approx(1.0, abs=1e-9)
    assert camera.how.startswith("D = -S/|S|")


@pytest.mark.parametrize("normal", NORMALS)
def test_back_and_forth_swing_is_seen_perpendicular_to_its_plane(normal):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    positions = _swinging_arm(n, 0.8 * np.sin(np.linspace(0.0, 4 * np.pi, 240)))
    camera = auto_camera(positions, DT, R_ARM, center=7)
    assert abs(np.dot(camera.direction, n)) == pytest.approx(1.0, abs=1e-9)
    assert "principal axis" in camera.how


def test_papers_sum_written_out():
    # a chain alone turning about the X axis: no rule decides the sign, the paper's D = -S/|S| is kept
    positions = _swinging_arm((1, 0, 0), np.linspace(0.0, 1.5, 20))[:, list(R_ARM)]
    s = np.zeros(3)
    for t in range(19):
        for a, b in ((0, 1), (1, 2)):
            u = np.cross(positions[t, b] - positions[t, a], positions[t + 1, b] - positions[t, a])
            v = np.cross(positions[t + 1, b] - positions[t, a], positions[t + 1, a] - positions[t, a])
            for w in (u, v):
                if np.linalg.norm(w) > 1e-12:
                    s += w / np.linalg.norm(w)
    camera = auto_camera(positions, DT, (0, 1, 2), front=FRONT)
    np.testing.assert_allclose(camera.direction, -s / np.linalg.norm(s), atol=1e-12)
    assert "paper's sign" in camera.how
    np.testing.assert_allclose(camera.target, positions[:, 1].mean(axis=0))
    np.testing.assert_allclose(camera.position, camera.target - camera.distance * camera.direction)


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("normal, side, rule", [
    (FRONT, FRONT, "the side the character faces"),      # frontal swing: seen from the front
    (UP, UP, "above the character"),                     # horizontal swing: seen from above
    ((1, 0, 0), (-1, 0, 0), "the side of the group"),    # sagittal swing of the right arm: from the right
], ids=["frontal", "horizontal", "sagittal"])
def test_sign_convention(normal, side, rule, reverse):
    angles = np.linspace(0.0, 2.0, 60)
    positions = _swinging_arm(normal, angles[::-1] if reverse else angles)
    camera = auto_camera(positions, DT, _figure_map(), "right_arm")
    assert np.dot(camera.position - camera.target, side) > 0.99 * camera.distance
    assert rule in camera.how and "front from the hips" in camera.how
    if np.allclose(normal, UP):   # looking down, the character's front at the top of the picture
        np.testing.assert_allclose(camera.up, FRONT, atol=1e-9)


def test_no_motion_gives_the_front_view_fallback():
    positions = standing(30)
    camera = auto_camera(positions, DT, _figure_map(), "right_arm")
    assert camera.how.startswith("fallback")
    np.testing.assert_allclose(camera.direction, -FRONT, atol=1e-12)
    np.testing.assert_allclose(camera.target, positions[0, 7])
    # tiny jitter is still no motion; a single frame too
    rng = np.random.default_rng(0)
    jitter = positions + rng.normal(0.0, 1e-6, positions.shape)
    assert auto_camera(jitter, DT, _figure_map(), "right_arm").how.startswith("fallback")
    assert auto_camera(positions[:1], DT, _figure_map(), "right_arm").how.startswith("fallback")


def test_window_selects_the_frames():
    still = standing(40)
    moving = _swinging_arm(FRONT, np.linspace(0.0, 2.0, 40))
    positions = np.concatenate([moving, still], axis=0)
    inside = auto_camera(positions, DT, _figure_map(), "right_arm", window=(0, 40))
    outside = auto_camera(positions, DT, _figure_map(), "right_arm", window=(40, 80))
    assert inside.how.startswith("D =") and outside.how.startswith("fallback")

    class Result:  # anything with .window, like an ExaggerationResult
        window = (0, 40)
    np.testing.assert_array_equal(auto_camera(positions, DT, _figure_map(), "right_arm", Result()).direction,
                                  inside.direction)
    np.testing.assert_allclose(inside.target, positions[:40, 7].mean(axis=0))
    with pytest.raises(ValueError, match="window"):
        auto_camera(positions, DT, _figure_map(), "right_arm", window=(50, 90))


def test_size_weighted_variant_follows_the_big_link():
    # two links turning about fixed roots at the same rate, one ten times longer, in perpendicular planes
    angles = np.linspace(0.0, 1.0, 30)
    positions = np.zeros((30, 4, 3))
    positions[:, 2] = (3.0, 0.0, 0.0)
    positions[:, 1] = np.stack([np.cos(angles), np.sin(angles), 0 * angles], axis=1)          # normal Z
    positions[:, 3] = positions[:, 2] + 0.1 * np.stack([0 * angles, np.cos(angles), np.sin(angles)], axis=1)
    chains = ((0, 1), (2, 3))
    plain = auto_camera(positions, DT, chains, center=1, front=FRONT)
    weighted = auto_camera(positions, DT, chains, center=1, front=FRONT, weighted=True)
    assert abs(plain.direction[2]) == pytest.approx(abs(plain.direction[0]), abs=1e-9)   # equal counts
    assert abs(weighted.direction[2]) > 0.9999                                          # the big one
    assert "size-weighted" in weighted.how
    terms = view_terms(positions, np.array([[0, 1], [2, 3]]), 0, 30, True, 0.0)
    assert len(terms) == 29 * 2   # V is 0 for a fixed root: skipped


def test_distance_given_and_default():
    positions = _swinging_arm(FRONT, np.linspace(0.0, 2.0, 30))
    given = auto_camera(positions, DT, _figure_map(), "right_arm", distance=4.0)
    assert np.linalg.norm(given.position - given.target) == pytest.approx(4.0)
    default = auto_camera(positions, DT, _figure_map(), "right_arm")
    doubled = auto_camera(positions * 2, DT, _figure_map(), "right_arm")
    assert doubled.distance == pytest.approx(2 * default.distance)
    np.testing.assert_allclose(doubled.direction, default.direction, atol=1e-9)
    height = 1.65 - 0.03
    assert default.distance == pytest.approx(1.3 * height / (2 * np.tan(np.radians(20.0))), rel=1e-9)


def test_camera_never_under_the_floor():
    # the arm turns in a tilted plane whose front side is below: the camera goes to the other side
    n = np.array([0.0, 0.6, -0.8])
    positions = _swinging_arm(n, np.linspace(0.0, 2.0, 40))
    camera = auto_camera(positions, DT, _figure_map(), "right_arm", distance=3.0)
    assert camera.position[1] >= positions[..., 1].min()
    assert abs(np.dot(camera.direction, n)) == pytest.approx(1.0, abs=1e-9)


def test_json_round_trip_and_errors(tmp_path):
    camera = auto_camera(_swinging_arm(FRONT, np.linspace(0, 2, 30)) * 100, DT, _figure_map(), "right_arm",
                         unit_scale=0.01)
    text = camera.to_json()
    data = json.loads(text)
    assert data["format"] == "workbench-camera" and set(data) >= {"position", "target", "up", "fov_deg"}
    again = CameraPlacement.from_json(text)
    for name in ("position", "target", "up", "direction"):
        np.testing.assert_allclose(getattr(again, name), getattr(camera, name), rtol=0, atol=1e-12)
    assert (again.fov_deg, again.distance, again.how, again.unit_scale) == \
        (camera.fov_deg, camera.distance, camera.how, camera.unit_scale)
    metres = camera.in_meters()
    np.testing.assert_allclose(metres.position, camera.position * 0.01)
    assert metres.unit_scale == 1.0
    broken = dict(data, up=[0, 1])
    with pytest.raises(ValueError, match="'up'"):
        CameraPlacement.from_dict(broken)
    with pytest.raises(ValueError, match="'fov_deg'"):
        CameraPlacement.from_dict(dict(data, fov_deg=-3))
    with pytest.raises(ValueError, match="'version'"):
        CameraPlacement.from_dict(dict(data, version=7))
    with pytest.raises(ValueError, match="line 1"):
        CameraPlacement.from_json("{not json", "cam.json")
    with pytest.raises(ValueError, match="'target'"):
        CameraPlacement.from_dict({k: v for k, v in data.items() if k != "target"})


def test_classic_views():
    positions = _swinging_arm(UP, np.linspace(0, 2, 30))
    views = classic_views(positions, _figure_map())
    assert set(views) == {"front", "side", "top"}
    np.testing.assert_allclose(views["front"].direction, -FRONT, atol=1e-12)
    np.testing.assert_allclose(views["side"].direction, (1, 0, 0), atol=1e-12)   # from the right (-X)
    np.testing.assert_allclose(views["top"].direction, -UP, atol=1e-12)
    np.testing.assert_allclose(views["top"].up, FRONT, atol=1e-12)
    for view in views.values():
        assert abs(np.dot(view.up, view.direction)) < 1e-12
        np.testing.assert_allclose(view.target, positions.reshape(-1, 3).mean(axis=0))
    grouped = classic_views(positions, _figure_map(), "right_arm")
    np.testing.assert_allclose(grouped["side"].target, positions[:, 7].mean(axis=0))


@pytest.mark.parametrize("kwargs, message", [
    (dict(group="left_wing"), "unknown group"),
    (dict(group=None), "group is required"),
    (dict(group="right_arm", distance=-1.0), "distance"),
    (dict(group="right_arm", up_axis=5), "up_axis"),
])
def test_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        auto_camera(standing(5), DT, _figure_map(), **kwargs)
    with pytest.raises(ValueError, match="out of range"):
        auto_camera(standing(5), DT, (6, 7, 99))


# ---------------------------------------------------------------- real clips

@pytest.fixture(scope="module")
def clip_map():
    from workbench.motion import bodymap
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics

    def get(path):
        motion = load_bvh(path)
        return motion, forward_kinematics(motion), bodymap.body_map(motion.skeleton)
    return get


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clips_every_group(path, clip_map):
    motion, positions, body = clip_map(path)
    floor = positions[..., 1].min()
    for group in body.groups:
        camera = auto_camera(positions, motion.frame_time, body, group, unit_scale=motion.unit_scale)
        assert np.linalg.norm(camera.direction) == pytest.approx(1.0)
        assert abs(np.dot(camera.up, camera.direction)) < 1e-9
        assert camera.position[1] >= floor, group
        assert 1.5 < camera.distance * motion.unit_scale < 4.0   # frames a 1.5-1.9 m character
        assert camera.how.startswith(("D =", "principal axis"))


@pytest.mark.shared_data
def test_real_wave_is_seen_from_the_front(clip_map):
    path = next((p for p in CLIPS if p.name.startswith("wave-right-hand")), None)
    if path is None:
        pytest.skip("the Bandai Namco wave clip is not in ../shared/data/bvh")
    motion, positions, body = clip_map(path)
    camera = auto_camera(positions, motion.frame_time, body, "right_arm")
    front = -classic_views(positions, body)["front"].direction
    assert np.dot(camera.position - camera.target, front) > 0.5 * camera.distance
