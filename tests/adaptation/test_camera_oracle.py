"""The camera module's parts on cases worked out by hand: the placement's file
format, the window and group inputs, the character's front and height, the
paper's terms and their sum, the sign rules, the descriptions, projection and
framing."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from adaptation.figures import R_ARM, standing
from workbench.adaptation import camera as cam
from workbench.adaptation.camera import (CameraPlacement, auto_camera, character_front, character_height,
                                         classic_views, frame_points, framed, project, view_basis,
                                         view_direction, view_terms)
from workbench.motion.bodymap import BodyMap, LimbGroup, Segment

DT = 1.0 / 120.0
X, Y, Z = np.eye(3)


def _placement(**changes):
    values = dict(position=np.array([1.0, 2.0, 3.0]), target=np.array([1.0, 2.0, 0.0]), up=Y.copy(),
                  direction=-Z, fov_deg=40.0, distance=3.0, how="made by hand", unit_scale=0.01)
    values.update(changes)
    return CameraPlacement(**values)


def _figure_map(chains=(R_ARM,), points=R_ARM, center=7, hips=True, shoulders=False) -> BodyMap:
    segments = {}
    if hips:
        segments.update(left_thigh=Segment("left_thigh", 9, 10), right_thigh=Segment("right_thigh", 13, 14))
    if shoulders:
        segments.update(left_upper_arm=Segment("left_upper_arm", 3, 4),
                        right_upper_arm=Segment("right_upper_arm", 6, 7))
    groups = {"right_arm": LimbGroup("right_arm", 6, center, points, ("right_upper_arm",), chains),
              "left_arm": LimbGroup("left_arm", 3, 4, (3, 4, 5), ("left_upper_arm",), ((3, 4, 5),))}
    return BodyMap(segments=segments, groups=groups, how="test")


def _turning_arm(n_frames=30, normal=Z):
    """The stick figure's right forearm (7 -> 8) turning about the elbow in the plane normal to ``normal``."""
    positions = standing(n_frames)
    e1 = np.cross(normal, X if abs(normal[0]) < 0.9 else Y)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    for t, a in enumerate(np.linspace(0.0, 1.5, n_frames)):
        positions[t, 8] = positions[t, 7] + 0.3 * (np.cos(a) * e1 + np.sin(a) * e2)
    return positions


# ---------------------------------------------------------------- the file format

def test_placement_to_dict_and_json():
    placement = _placement()
    data = placement.to_dict()
    assert data == {"format": "workbench-camera", "version": 1, "position": [1.0, 2.0, 3.0],
                    "target": [1.0, 2.0, 0.0], "up": [0.0, 1.0, 0.0], "direction": [0.0, 0.0, -1.0],
                    "fov_deg": 40.0, "distance": 3.0, "unit_scale": 0.01, "how": "made by hand"}
    assert all(type(x) is float for x in data["position"] + [data["fov_deg"]])
    text = placement.to_json()
    assert json.loads(text) == data and '\n  "format": "workbench-camera"' in text
    assert "\n" not in placement.to_json(indent=None)
    with pytest.raises(ValueError):
        _placement(position=np.array([np.nan, 0.0, 0.0])).to_json()


def test_placement_read_back_with_defaults():
    data = _placement().to_dict()
    for name in ("format", "version", "unit_scale", "how"):
        del data[name]
    data["fov_deg"] = 35        # an int is a number
    again = CameraPlacement.from_dict(data)
    assert again.unit_scale == 1.0 and again.how == "" and again.fov_deg == 35.0
    assert isinstance(again.fov_deg, float)
    np.testing.assert_array_equal(again.position, [1.0, 2.0, 3.0])
    assert CameraPlacement.from_dict(dict(data, position=(1, 2, 3))).position.dtype == np.float64


@pytest.mark.parametrize("change, message", [
    (dict(format="blender-camera"), "cam.json: field 'format' is 'blender-camera', expected 'workbench-camera'"),
    (dict(version=True), r"cam.json: field 'version' is True, this reader knows 1\.\.1"),
    (dict(version=0), r"field 'version' is 0, this reader knows 1\.\.1"),
    (dict(version=2), r"field 'version' is 2"),
    (dict(version=1.0), r"field 'version' is 1\.0"),
    (dict(position=None), "cam.json: field 'position' must be 3 finite numbers, got None"),
    (dict(target=[0, 1, True]), r"field 'target' must be 3 finite numbers, got \[0, 1, True\]"),
    (dict(up=[0, "1", 0]), "field 'up' must be 3 finite numbers"),
    (dict(up=[0, 1, 0, 0]), "field 'up' must be 3 finite numbers"),
    (dict(direction=[0, 0, float("inf")]), "field 'direction' must be 3 finite numbers"),
    (dict(direction={"x": 1}), "field 'direction' must be 3 finite numbers"),
    (dict(fov_deg=0), "cam.json: field 'fov_deg' must be a positive number, got 0"),
    (dict(fov_deg=True), "field 'fov_deg' must be a positive number, got True"),
    (dict(distance=-2.0), "field 'distance' must be a positive number, got -2.0"),
    (dict(distance=float("nan")), "field 'distance' must be a positive number"),
    (dict(distance="3"), "field 'distance' must be a positive number, got '3'"),
    (dict(unit_scale=0.0), "field 'unit_scale' must be a positive number, got 0.0"),
    (dict(how=3), "cam.json: field 'how' must be a string"),
])
def test_placement_fields_are_checked(change, message):
    data = dict(_placement().to_dict(), **change)
    with pytest.raises(ValueError, match=message):
        CameraPlacement.from_dict(data, "cam.json")


@pytest.mark.parametrize("name", ["position", "target", "up", "direction", "fov_deg", "distance"])
def test_placement_missing_fields(name):
    data = _placement().to_dict()
    del data[name]
    message = f"field '{name}' must be a positive number, got None" if name in ("fov_deg", "distance") \
        else f"cam.json: missing field '{name}'"
    with pytest.raises(ValueError, match=message):
        CameraPlacement.from_dict(data, "cam.json")


def test_placement_from_something_else():
    with pytest.raises(ValueError, match="<camera>: a camera must be a JSON object, got list"):
        CameraPlacement.from_dict([1, 2])
    with pytest.raises(ValueError, match=r"cam.json: line 2: not JSON \("):
        CameraPlacement.from_json('{"format": "workbench-camera",\n oops}', "cam.json")
    with pytest.raises(ValueError, match="cam.json: a camera must be a JSON object, got str"):
        CameraPlacement.from_json('"text"', "cam.json")


def test_in_meters():
    placement = _placement()
    metres = placement.in_meters()
    np.testing.assert_allclose(metres.position, [0.01, 0.02, 0.03])
    np.testing.assert_allclose(metres.target, [0.01, 0.02, 0.0])
    assert metres.distance == pytest.approx(0.03)
    np.testing.assert_array_equal(metres.up, Y)
    np.testing.assert_array_equal(metres.direction, -Z)
    assert (metres.fov_deg, metres.how, metres.unit_scale) == (40.0, "made by hand", 1.0)
    metres.up[0] = 5.0
    assert placement.up[0] == 0.0


# ---------------------------------------------------------------- window and group

def test_window_forms_and_bounds():
    positions = _turning_arm(30)
    positions[:10, 7] += [0.0, 0.0, 1.0]           # the elbow elsewhere in the first 10 frames
    whole = auto_camera(positions, DT, R_ARM, center=7, front=Z)
    np.testing.assert_allclose(whole.target, positions[:, 7].mean(axis=0))
    for window in ((10, 30), [10.7, 30], np.array([10, 30])):
        camera = auto_camera(positions, DT, R_ARM, center=7, front=Z, window=window)
        np.testing.assert_allclose(camera.target, positions[10:, 7].mean(axis=0))
    for window in ((-1, 5), (5, 5), (6, 5), (0, 31)):
        with pytest.raises(ValueError, match=rf"window \({window[0]}, {window[1]}\) is not inside the clip's 30 frames"):
            auto_camera(positions, DT, R_ARM, center=7, window=window)
    for window in (5, (1, 2, 3), ("a", "b")):
        with pytest.raises(ValueError, match="window must be \\(first, stop\\) frame indices, got"):
            auto_camera(positions, DT, R_ARM, center=7, window=window)
    # the first and the last frame may be the window's
    assert auto_camera(positions, DT, R_ARM, center=7, front=Z, window=(0, 1)).how.startswith("fallback")
    assert auto_camera(positions, DT, R_ARM, center=7, front=Z, window=(29, 30)).how.startswith("fallback")


def test_group_points_from_a_body_map():
    positions = _turning_arm(20)
    body = _figure_map()
    np.testing.assert_allclose(auto_camera(positions, DT, body, "right_arm").target, positions[:, 7].mean(axis=0))
    # the center given overrides the group's; a group without chains is one chain of its points
    np.testing.assert_allclose(auto_camera(positions, DT, body, "right_arm", center=8).target,
                               positions[:, 8].mean(axis=0))
    no_chains = _figure_map(chains=())
    a = auto_camera(positions, DT, no_chains, "right_arm")
    b = auto_camera(positions, DT, body, "right_arm")
    np.testing.assert_allclose(a.direction, b.direction, atol=1e-12)
    assert a.how == b.how
    with pytest.raises(ValueError, match=r"group is required with a body map \(one of \['left_arm', 'right_arm'\]\)"):
        auto_camera(positions, DT, body)
    with pytest.raises(ValueError, match=r"unknown group 'tail'; the body map has \['left_arm', 'right_arm'\]"):
        auto_camera(positions, DT, body, "tail")
    with pytest.raises(ValueError, match="point index 17 out of range for 17 points"):
        auto_camera(positions, DT, body, "right_arm", center=17)


def test_group_points_given_as_indices():
    positions = _turning_arm(20)
    # one chain: the center is its middle point (index 2 of 4)
    camera = auto_camera(positions, DT, [1, 6, 7, 8], front=Z)
    np.testing.assert_allclose(camera.target, positions[:, 7].mean(axis=0))
    camera = auto_camera(positions, DT, np.array([6, 7, 8]), front=Z)       # numpy integers
    np.testing.assert_allclose(camera.target, positions[:, 7].mean(axis=0))
    # several chains: the middle of the first
    camera = auto_camera(positions, DT, [(0, 1, 2), (6, 7, 8)], front=Z)
    np.testing.assert_allclose(camera.target, positions[:, 1].mean(axis=0))
    with pytest.raises(ValueError, match="pass a BodyMap and a group, or the group's point indices"):
        auto_camera(positions, DT, None)
    for chains in ([], [(6, 7), ()]):
        with pytest.raises(ValueError, match="the group has no points"):
            auto_camera(positions, DT, chains)
    with pytest.raises(ValueError, match="point index -1 out of range for 17 points"):
        auto_camera(positions, DT, (-1, 7, 8))
    with pytest.raises(ValueError, match="point index 17 out of range"):
        auto_camera(positions, DT, (6, 7, 8), center=17)


def test_links_shared_by_two_chains_count_once():
    """Two chains share the link 0 -> 1; it turns in the XY plane, the two ends
    in the YZ plane. Counted once, the sum of unit terms is by hand."""
    n = 10
    a = np.linspace(0.0, 1.0, n)
    positions = np.zeros((n, 4, 3))
    positions[:, 1] = np.stack([np.cos(a), np.sin(a), 0 * a], axis=1)                 # normal +Z
    positions[:, 2] = positions[:, 1] + np.stack([0 * a, np.cos(a), np.sin(a)], axis=1)
    positions[:, 3] = positions[:, 1] + np.stack([0 * a, np.cos(a + 0.1), np.sin(a + 0.1)], axis=1)
    terms = view_terms(positions, cam._links([(0, 1, 2), (0, 1, 3), (2, 2)]), 0, n, False, 1e-12)
    by_hand = view_terms(positions, np.array([[0, 1], [1, 2], [1, 3]]), 0, n, False, 1e-12)
    np.testing.assert_allclose(terms, by_hand)
    np.testing.assert_array_equal(cam._links([(0, 1, 2), (0, 1, 3), (2, 2)]), [[0, 1], [1, 2], [1, 3]])
    assert cam._links([(4,)]).shape == (0, 2)


# ---------------------------------------------------------------- height and front

def test_character_height_is_the_median_extent():
    positions = np.zeros((3, 2, 3))
    positions[:, 1, 1] = [1.0, 5.0, 2.0]      # extents 1, 5, 2: the median is 2
    positions[:, 0, 1] = [0.0, 0.0, 0.0]
    assert character_height(positions) == 2.0
    positions[:, 1, 2] = [7.0, 7.0, 7.0]      # along Z
    assert character_height(positions, up_axis=2) == 7.0
    assert character_height(np.zeros((0, 2, 3))) == 0.0


def test_character_front():
    positions = standing(5)
    f, how = character_front(positions, front=[0.0, 3.0, -2.0])      # its vertical part is dropped
    np.testing.assert_allclose(f, -Z)
    assert how == "given"
    with pytest.raises(ValueError, match=r"front \[0, 1, 0\] has no horizontal component"):
        character_front(positions, front=[0, 1, 0])
    f, how = character_front(positions, _figure_map())               # left at +X, Y up: front +Z
    np.testing.assert_allclose(f, Z, atol=1e-12)
    assert how == "from the hips"
    f, how = character_front(positions, _figure_map(hips=False, shoulders=True))
    np.testing.assert_allclose(f, Z, atol=1e-12)
    assert how == "from the shoulders"
    # hips on top of each other: the shoulders decide
    stacked = positions.copy()
    stacked[:, 13] = stacked[:, 9]
    f, how = character_front(stacked, _figure_map(shoulders=True))
    assert how == "from the shoulders"
    # a lateral of 1e-8 on a 1.6 tall figure still counts (the bar is 1e-9 x the height)
    nearly = positions.copy()
    nearly[:, 13] = nearly[:, 9] - [1e-8, 0.0, 0.0]
    f, how = character_front(nearly, _figure_map())
    assert how == "from the hips"
    np.testing.assert_allclose(f, Z, atol=1e-9)
    # the lateral is averaged over the frames and made horizontal
    turned = positions.copy()
    turned[:, 9] = turned[:, 13] + [0.0, 0.5, -0.2]                  # left hip behind and above the right
    f, _ = character_front(turned, _figure_map())                    # left -Z, up Y: front (-Z) x Y = +X
    np.testing.assert_allclose(f, X, atol=1e-12)
    for body in (None, _figure_map(hips=False), R_ARM):
        f, how = character_front(stacked, body)
        np.testing.assert_array_equal(f, Z)
        assert how == "convention (+Z, or -Y when Z is up)"
    np.testing.assert_array_equal(character_front(stacked, None, up_axis=2)[0], -Y)
    np.testing.assert_array_equal(character_front(stacked, None, up_axis=0)[0], Z)


# ---------------------------------------------------------------- the paper's terms and their sum

def test_view_terms_by_hand():
    positions = np.zeros((3, 2, 3))
    positions[:, 1] = [1.0, 0.0, 0.0]
    positions[1] = [[0.0, 0.5, 0.0], [1.0, 1.0, 0.0]]                # frame 1: both ends moved
    positions[2] = positions[1]
    links = np.array([[0, 1]])
    # frames 0 -> 1: U = (1,0,0) x (1,1,0) = (0,0,1), V = (1,1,0) x (0,0.5,0) = (0,0,0.5); 1 -> 2: none
    np.testing.assert_allclose(view_terms(positions, links, 0, 3, True, 0.0), [[0, 0, 1], [0, 0, 0.5]])
    np.testing.assert_allclose(view_terms(positions, links, 0, 3, False, 0.0), [[0, 0, 1], [0, 0, 1]])
    np.testing.assert_allclose(view_terms(positions, links, 0, 2, True, 0.5), [[0, 0, 1]])   # 0.5 is not > 0.5
    assert view_terms(positions, links, 1, 3, True, 0.0).shape == (0, 3)   # the window has no motion
    assert view_terms(positions, links, 0, 1, True, 0.0).shape == (0, 3)   # one frame
    assert view_terms(positions, np.zeros((0, 2), dtype=np.int64), 0, 3, True, 0.0).shape == (0, 3)


def test_view_direction_sum_and_cancelling():
    direction, how = view_direction(np.array([[0.0, 0.0, 2.0], [0.0, 1.0, 0.0]]))
    np.testing.assert_allclose(direction, -np.array([0.0, 1.0, 2.0]) / math.sqrt(5.0))
    assert how == "D = -S/|S|"
    # |S| = 2 is exactly 5 % of the total length 40: still the sum
    direction, how = view_direction(np.array([[21.0, 0.0, 0.0], [-19.0, 0.0, 0.0]]))
    np.testing.assert_array_equal(direction, [-1.0, 0.0, 0.0])
    assert how == "D = -S/|S|"
    # |S| = 2 under 5 % of 42: the principal axis, with the sign of -S
    for sign in (1.0, -1.0):
        direction, how = view_direction(sign * np.array([[21.0, 0.0, 0.0], [-19.0, 0.0, 0.0],
                                                        [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
        np.testing.assert_allclose(direction, [-sign, 0.0, 0.0], atol=1e-12)
        assert how == "principal axis of the normals (the signed sum cancels: back-and-forth motion)"
    # the same with a small sum (|S| = 0.01 of unit terms): the sign of -S still decides
    for sign in (1.0, -1.0):
        direction, how = view_direction(sign * np.array([[1.0, 0.0, 0.0], [-0.99, 0.0, 0.0]]))
        np.testing.assert_allclose(direction, [-sign, 0.0, 0.0], atol=1e-12)
        assert how.startswith("principal axis")
    assert view_direction(np.zeros((0, 3))) == (None, "no motion")


@pytest.mark.parametrize("direction, hint, expected, rule", [
    # exactly 0.2 along the front: the front rule
    ((math.sqrt(0.96), 0.0, 0.2), None, (-math.sqrt(0.96), 0.0, -0.2), "camera on the side the character faces"),
    ((0.0, 0.0, -1.0), None, (0.0, 0.0, -1.0), "camera on the side the character faces"),
    ((0.8, 0.0, -0.6), None, (0.8, 0.0, -0.6), "camera on the side the character faces"),
    ((0.8, -0.6, 0.0), None, (0.8, -0.6, 0.0), "camera above the character"),
    ((math.sqrt(0.96), 0.2, 0.0), None, (-math.sqrt(0.96), -0.2, 0.0), "camera above the character"),
    ((0.0, -1.0, 0.0), None, (0.0, -1.0, 0.0), "camera above the character"),
    ((-1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), "camera on the side of the group"),
    ((-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), "camera on the side of the group"),
    ((math.sqrt(0.96), 0.0, 0.0), (0.2 / math.sqrt(0.96), math.sqrt(1 - 0.04 / 0.96), 0.0), None,
     "camera on the side of the group"),
    ((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), "the paper's sign of S"),
    ((1.0, 0.19, 0.19), (0.0, 1.0, 0.0), (1.0, 0.19, 0.19), "the paper's sign of S"),
])
def test_sign_rules(direction, hint, expected, rule):
    direction = np.asarray(direction)
    hint = None if hint is None else np.asarray(hint)
    flipped, how = cam._choose_sign(direction, Z, Y, hint, True)
    assert how == rule
    if expected is None:       # exactly 0.2 along the side: the side rule flips it
        expected = -direction
    np.testing.assert_array_equal(flipped, np.asarray(expected))
    if rule == "the paper's sign of S":
        assert cam._choose_sign(direction, Z, Y, hint, False)[1] == "the sign of the summed normals"


def test_camera_up_looking_straight_down_and_almost():
    np.testing.assert_allclose(cam._camera_up(-Y, Y, Z), Z)
    almost = np.array([0.0, -1.0, 1e-7]) / math.hypot(1.0, 1e-7)       # the up's projection is 1e-7 long
    np.testing.assert_allclose(cam._camera_up(almost, Y, Z), Z, atol=1e-6)
    tilted = np.array([0.0, -1.0, 1e-5]) / math.hypot(1.0, 1e-5)       # 1e-5: the projected up itself
    projected = Y - np.dot(Y, tilted) * tilted
    np.testing.assert_allclose(cam._camera_up(tilted, Y, X), projected / np.linalg.norm(projected), atol=1e-12)


def test_default_distance():
    positions = standing(4)
    height = 1.65 - 0.03
    assert cam._default_distance(positions, 1, 60.0) == pytest.approx(1.3 * height / (2 * math.tan(math.pi / 6)))
    flat = np.zeros((2, 3, 3))
    flat[:, 1, 0] = 2.0
    flat[:, 2, 2] = 0.5                # no height: the widest extent, 2
    assert cam._default_distance(flat, 1, 60.0) == pytest.approx(1.3 * 2.0 / (2 * math.tan(math.pi / 6)))
    assert cam._default_distance(np.zeros((2, 3, 3)), 1, 60.0) == pytest.approx(1.3 / (2 * math.tan(math.pi / 6)))
    small = flat * 0.1                 # a widest extent under 1 counts as 1
    assert cam._default_distance(small, 1, 60.0) == pytest.approx(1.3 / (2 * math.tan(math.pi / 6)))


# ---------------------------------------------------------------- auto_camera end to end

def _end_moving(step, pole=1.0, n_frames=3):
    """A link 0.1 long at the origin (along X) whose end moves ``step`` along Z a frame;
    a pole ``pole`` tall (the character's height) stands still beside it."""
    positions = np.zeros((n_frames, 4, 3))
    positions[:, 1] = [0.1, 0.0, 0.0]
    positions[:, 1, 2] = step * np.arange(n_frames)
    positions[:, 2] = [1.0, 0.0, 0.0]
    positions[:, 3] = [1.0, pole, 0.0]
    return positions


@pytest.mark.parametrize("step, pole, frame_time, min_speed, moves", [
    # |U| = 0.1 x step against min_speed x height x frame_time x 0.1 x height
    (0.0051, 1.0, 1.0, 0.005, True), (0.0049, 1.0, 1.0, 0.005, False),
    (0.0051 * 0.5, 1.0, 0.5, 0.005, True), (0.0049 * 0.5, 1.0, 0.5, 0.005, False),
    (0.0101, 1.0, 1.0, 0.01, True), (0.0099, 1.0, 1.0, 0.01, False),
    # twice as tall, the bar is four times higher (0.005 x 2 x 0.1 x 2 = 0.002)
    (0.021, 2.0, 1.0, 0.005, True), (0.019, 2.0, 1.0, 0.005, False),
    # no height at all: it counts as 1
    (0.0051, 0.0, 1.0, 0.005, True), (0.0049, 0.0, 1.0, 0.005, False),
])
def test_motion_threshold_in_heights_per_second(step, pole, frame_time, min_speed, moves):
    given = {} if min_speed == 0.005 else {"min_speed": min_speed}       # 0.005 is the default
    camera = auto_camera(_end_moving(step, pole), frame_time, [(0, 1)], center=0, front=Z, **given)
    assert camera.how.startswith("D =") is moves


def test_descriptions_in_full():
    body = _figure_map()
    frontal = _turning_arm(30, Z)
    assert auto_camera(frontal, DT, body, "right_arm").how == (
        "D = -S/|S|; camera on the side the character faces; distance frames the character; front from the hips")
    assert auto_camera(frontal, DT, body, "right_arm", weighted=True, distance=2.0).how == (
        "D = -S/|S| (size-weighted); camera on the side the character faces; distance given; front from the hips")
    assert auto_camera(frontal, DT, body, "right_arm", side="paper").how == (
        "D = -S/|S|; the paper's side (sign of -S kept); distance frames the character; front from the hips")
    assert auto_camera(frontal, DT, body, "right_arm", side="paper", weighted=True, front=Z).how == (
        "D = -S/|S| (size-weighted); the paper's side (sign of -S kept); distance frames the character; "
        "front given")
    assert auto_camera(standing(5), DT, R_ARM).how == (
        "fallback: front view (no motion of the group in the window); distance frames the character; "
        "front convention (+Z, or -Y when Z is up)")


def test_paper_side_keeps_the_sign_of_the_sum():
    frontal = _turning_arm(30, Z)
    # the forearm turns from -Y towards +X... about +Z or -Z: its own sum says which
    terms = view_terms(frontal, np.array([[6, 7], [7, 8]]), 0, 30, False, 1e-12)
    s = terms.sum(axis=0)
    paper = auto_camera(frontal, DT, _figure_map(), "right_arm", side="paper")
    np.testing.assert_allclose(paper.direction, -s / np.linalg.norm(s), atol=1e-12)
    facing = auto_camera(frontal, DT, _figure_map(), "right_arm")
    assert np.dot(facing.position - facing.target, Z) > 0.99 * facing.distance
    reversed_paper = auto_camera(frontal[::-1], DT, _figure_map(), "right_arm", side="paper")
    np.testing.assert_allclose(reversed_paper.direction, -paper.direction, atol=1e-9)


def test_side_of_the_group_needs_the_center_off_the_body_axis():
    """A sagittal swing (normal along X): the right arm's elbow is 0.2 to the right of the
    body's mean (5 % of the 1.62 height is 0.081), so the camera is at the right (-X)."""
    positions = _turning_arm(30, X)
    camera = auto_camera(positions, DT, _figure_map(), "right_arm", front=Z)
    assert "camera on the side of the group" in camera.how
    assert np.dot(camera.position - camera.target, -X) > 0.99 * camera.distance
    # a center on the body's axis (the spine, point 1, at x = 0): no side, the sign of the sum
    centred = auto_camera(positions, DT, R_ARM, center=1, front=Z)
    assert "the paper's sign of S" in centred.how


def test_checks_of_the_arguments():
    positions = _turning_arm(10)
    for kwargs, message in ((dict(side="left"), r"side must be one of \('facing', 'paper'\), got 'left'"),
                            (dict(frame_time=0.0), "frame_time must be positive, got 0.0"),
                            (dict(frame_time=float("nan")), "frame_time must be positive, got nan"),
                            (dict(fov_deg=0.0), r"fov_deg must be in \(0, 180\), got 0.0"),
                            (dict(fov_deg=180.0), r"fov_deg must be in \(0, 180\), got 180.0"),
                            (dict(distance=0.0), "distance must be positive, got 0.0")):
        args = dict(frame_time=DT, **kwargs) if "frame_time" not in kwargs else kwargs
        with pytest.raises(ValueError, match=message):
            auto_camera(positions, body_map=R_ARM, **args)
    camera = auto_camera(positions, DT, R_ARM, fov_deg=179.0, distance=1e-6, front=Z, unit_scale=0.5)
    assert camera.fov_deg == 179.0 and camera.distance == 1e-6 and camera.unit_scale == 0.5
    camera = auto_camera(positions, DT, R_ARM, fov_deg=0.5)
    assert camera.fov_deg == 0.5 and camera.unit_scale == 1.0


def test_placement_geometry():
    positions = _turning_arm(30, Z)
    camera = auto_camera(positions, DT, _figure_map(), "right_arm", distance=2.5, fov_deg=30.0)
    np.testing.assert_allclose(camera.position, camera.target - 2.5 * camera.direction)
    assert camera.distance == 2.5 and camera.fov_deg == 30.0
    np.testing.assert_allclose(np.linalg.norm(camera.direction), 1.0)
    np.testing.assert_allclose(camera.up, Y, atol=1e-12)      # looking along -Z, the picture's top is Y
    assert isinstance(camera.distance, float) and isinstance(camera.fov_deg, float)


# ---------------------------------------------------------------- classic views

def test_classic_views_descriptions_and_targets():
    positions = _turning_arm(20)
    views = classic_views(positions, _figure_map(), distance=3.0, unit_scale=0.01)
    assert views["front"].how == "classic front view; front from the hips"
    assert views["side"].how == "classic side view, from the character's right; front from the hips"
    assert views["top"].how == "classic top view, the character's front at the top of the picture; front from the hips"
    for view in views.values():
        assert view.distance == 3.0 and view.unit_scale == 0.01
        np.testing.assert_allclose(view.position, view.target - 3.0 * view.direction)
    # a center alone (no group, no body map needed)
    for body in (None, _figure_map()):
        views = classic_views(positions, body, center=8, window=(5, 20))
        np.testing.assert_allclose(views["front"].target, positions[5:, 8].mean(axis=0))
    with pytest.raises(ValueError, match="point index 20 out of range for 17 points"):
        classic_views(positions, center=20)
    # Z up: the front is -Y by convention, the side view looks along up x front
    zup = positions[..., [0, 2, 1]]
    views = classic_views(zup, up_axis=2)
    np.testing.assert_allclose(views["front"].direction, Y)
    np.testing.assert_allclose(views["side"].direction, np.cross(Z, -Y))
    np.testing.assert_allclose(views["top"].direction, -Z)
    assert views["front"].how == "classic front view; front convention (+Z, or -Y when Z is up)"
    given = classic_views(positions, front=X)
    np.testing.assert_allclose(given["front"].direction, -X)
    assert given["front"].how == "classic front view; front given"
    default = classic_views(positions, fov_deg=60.0)
    assert default["front"].distance == pytest.approx(1.3 * 1.62 / (2 * math.tan(math.pi / 6)))


# ---------------------------------------------------------------- projection and framing

def test_view_basis_and_projection_by_hand():
    right, top, forward = view_basis([0.0, 0.0, -2.0], [0.0, 1.0, 0.5])
    np.testing.assert_allclose(right, X)
    np.testing.assert_allclose(top, Y)
    np.testing.assert_allclose(forward, -Z)
    with pytest.raises(ValueError, match="the camera's up is along its direction"):
        view_basis(Y, -2 * Y)
    camera = _placement(position=np.zeros(3), target=-Z, direction=-Z, up=Y, fov_deg=90.0)
    ndc = project(camera, [[1.0, 0.5, -2.0], [0.0, 0.0, 3.0]], aspect=2.0)
    np.testing.assert_allclose(ndc[0], [0.25, 0.25, 2.0], atol=1e-12)
    assert ndc[1, 2] == -3.0                                     # behind the camera
    assert project(camera, np.zeros((2, 4, 3)), 1.0).shape == (2, 4, 3)


def test_frame_points_by_hand():
    points = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, -0.5, 0.0]])
    camera = frame_points(points, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.0, how="h", unit_scale=0.1)
    assert camera.distance == pytest.approx(1.0)
    np.testing.assert_allclose(camera.position, [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(camera.target, 0.0, atol=1e-12)
    assert (camera.how, camera.unit_scale, camera.fov_deg) == ("h", 0.1, 90.0)
    # a wider picture needs only the height: 0.5
    wide = frame_points(points, -Z, Y, fov_deg=90.0, aspect=2.0, margin=0.0)
    assert wide.distance == pytest.approx(0.5)
    # a margin of 0.5 halves the usable half-picture: twice the distance
    assert frame_points(points, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.5).distance == pytest.approx(2.0)
    # a target given stays put: the far side (1.5 from it) decides
    kept = frame_points(points, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.0, target=[0.5, 0.0, 0.0])
    assert kept.distance == pytest.approx(1.5)
    np.testing.assert_allclose(kept.target, [0.5, 0.0, 0.0])
    # no target: it slides to the middle of the extremes (x 0..3: to 1.5), distance 1.5
    skewed = np.array([[3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    slid = frame_points(skewed, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.0)
    np.testing.assert_allclose(slid.target, [1.5, 0.0, 0.0], atol=1e-12)
    assert slid.distance == pytest.approx(1.5)
    # the same in y
    slid = frame_points(skewed[:, [1, 0, 2]], -Z, Y, fov_deg=90.0, aspect=4.0, margin=0.0)
    np.testing.assert_allclose(slid.target, [0.0, 1.5, 0.0], atol=1e-12)
    assert slid.distance == pytest.approx(1.5)
    # near and min_distance
    assert frame_points(points, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.0, near=4.0).distance == pytest.approx(4.0)
    deep = np.vstack([points, [[0.0, 0.0, 2.0]]])              # a point 2 nearer the camera than the rest
    assert frame_points(deep, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.0, near=4.0).distance == pytest.approx(
        4.0 + 2.0 - 0.4, abs=1e-9)
    assert frame_points(points, -Z, Y, fov_deg=90.0, aspect=1.0, margin=0.0,
                        min_distance=7.0).distance == 7.0
    assert frame_points(np.zeros((1, 3)), -Z, Y).distance == 1e-9


def test_frame_points_checks():
    for points in (np.zeros((0, 3)), [[0.0, np.nan, 0.0]]):
        with pytest.raises(ValueError, match="frame_points needs at least one finite point"):
            frame_points(points, -Z, Y)
    for kwargs in (dict(fov_deg=0.0), dict(fov_deg=180.0), dict(aspect=0.0), dict(margin=1.0), dict(margin=-0.1)):
        with pytest.raises(ValueError, match="need 0 < fov_deg < 180, aspect > 0 and 0 <= margin < 1; got"):
            frame_points(np.zeros((2, 3)), -Z, Y, **kwargs)
    assert frame_points(np.zeros((2, 3)), -Z, Y, margin=0.0, fov_deg=179.0, aspect=1e-3).distance > 0


def test_framed_keeps_or_drops_the_distance():
    positions = np.zeros((4, 3, 3))
    positions[:, 1] = [0.0, 2.0, 0.0]          # 2 tall: near = 0.1
    positions[:, 2] = [1.0, 1.0, 0.0]
    positions[2:, 2] = [9.0, 1.0, 0.0]         # out of the window (0, 2)
    placement = _placement(direction=-Z, up=Y, fov_deg=90.0, distance=50.0, how="auto", unit_scale=0.5)
    kept = framed(placement, positions, (0, 2), aspect=1.0, margin=0.0)
    assert kept.distance == 50.0 and kept.how == "auto; framed: every joint of the window in view"
    assert kept.unit_scale == 0.5 and kept.fov_deg == 90.0
    closest = framed(placement, positions, (0, 2), aspect=1.0, margin=0.0, keep_distance=False)
    # x 0..1 and y 0..2 around the slid target (0.5, 1): the height needs 1
    np.testing.assert_allclose(closest.target, [0.5, 1.0, 0.0], atol=1e-12)
    assert closest.distance == pytest.approx(1.0)
    flat = positions.copy()
    flat[..., 1] = 0.0                         # no height: it counts as 1, so near = 0.05
    near = framed(placement, flat[:, :1], (0, 2), aspect=1.0, margin=0.0, keep_distance=False)
    assert near.distance == pytest.approx(0.05)
    tall = positions[:, :2]                    # only the pole: near is 5 % of its 2
    assert framed(placement, tall, None, aspect=4.0, margin=0.0, keep_distance=False).distance == pytest.approx(1.0)
    one_point = positions[:, :1] * 0 + [0.0, 0.0, 0.0]
    one_point = np.concatenate([one_point, one_point + [0.0, 2.0, 0.0]], axis=1)
    assert framed(placement, one_point * [1, 0, 1], None, keep_distance=False).distance == pytest.approx(0.05)


def test_defaults_of_the_file_and_the_views():
    with pytest.raises(ValueError, match=r"^<camera>: line 1: not JSON \("):
        CameraPlacement.from_json("{not json")
    with pytest.raises(ValueError, match="^frame_points needs at least one finite point$"):
        frame_points(np.zeros((0, 3)), -Z, Y)
    with pytest.raises(ValueError, match="^the camera's up is along its direction: no picture orientation$"):
        view_basis(Y, Y)
    with pytest.raises(ValueError, match="^the group has no points$"):
        auto_camera(standing(3), DT, [])
    with pytest.raises(ValueError, match="^pass a BodyMap and a group, or the group's point indices as a chain "
                                         "or chains$"):
        auto_camera(standing(3), DT)
    points = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    camera = frame_points(points, -Z, Y)
    assert camera.how == "" and camera.unit_scale == 1.0 and camera.fov_deg == 40.0
    assert frame_points(points, -Z, Y, fov_deg=0.5).fov_deg == 0.5          # any angle above 0
    views = classic_views(standing(3))
    assert all(view.unit_scale == 1.0 and view.fov_deg == 40.0 for view in views.values())


def test_classic_views_center_given_with_a_group():
    positions = _turning_arm(20)
    views = classic_views(positions, _figure_map(), "right_arm", center=8)
    np.testing.assert_allclose(views["side"].target, positions[:, 8].mean(axis=0))


def test_default_distance_of_a_small_character_and_other_axes():
    tan = 2 * math.tan(math.pi / 6)
    small = standing(3) * 0.5                        # 0.81 tall: its own height, not 1
    assert cam._default_distance(small, 1, 60.0) == pytest.approx(1.3 * 0.81 / tan)
    zup = standing(3)[..., [0, 2, 1]]               # Z up: the height is along Z
    assert cam._default_distance(zup, 2, 60.0) == pytest.approx(1.3 * 1.62 / tan)
    # no height: the widest extent of one axis (x from 5 to 7), not of all coordinates together
    flat = np.zeros((2, 3, 3))
    flat[:, :, 0] = [5.0, 6.0, 7.0]
    flat[:, 2, 2] = 0.5
    assert cam._default_distance(flat, 1, 60.0) == pytest.approx(1.3 * 2.0 / tan)


def test_points_on_the_camera_plane_project_without_warnings():
    camera = _placement(position=np.zeros(3), target=-Z, direction=-Z, up=Y, fov_deg=90.0)
    ndc = project(camera, [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], aspect=1.0)   # depth 0
    assert ndc[0, 0] == np.inf and ndc[0, 2] == 0.0
    assert np.isnan(ndc[1, 0])


def test_framed_uses_the_aspect_and_the_height():
    positions = np.zeros((2, 2, 3))
    positions[:, 1] = [4.0, 1.0, 0.0]                # 4 wide, 1 tall
    placement = _placement(direction=-Z, up=Y, fov_deg=90.0, distance=1e-3)
    # a picture a quarter as wide as tall: the width decides, 2 / (1 x 0.25)
    narrow = framed(placement, positions, aspect=0.25, margin=0.0, keep_distance=False)
    assert narrow.distance == pytest.approx(8.0)
    # a pole 2 tall seen from above: nothing to fit in the picture, only the near limit,
    # 5 % of the height (0.1) in front of its top, 1 above its middle
    pole = np.zeros((2, 2, 3))
    pole[:, 1] = [0.0, 2.0, 0.0]
    above = _placement(direction=-Y, up=Z, fov_deg=90.0, distance=1e-3)
    assert framed(above, pole, margin=0.0, keep_distance=False).distance == pytest.approx(1.1)


def test_flip_above_the_floor_is_described():
    # the arm turns in a plane whose front side is below the floor (as in test_auto_camera)
    positions = _turning_arm(40, np.array([0.0, 0.6, -0.8]))
    camera = auto_camera(positions, DT, _figure_map(), "right_arm", distance=3.0)
    assert camera.how == ("D = -S/|S|; "
                          "camera on the side the character faces, flipped to keep the camera above "
                          "the floor; distance given; front from the hips")
    assert camera.position[1] >= positions[..., 1].min()


def test_motion_threshold_with_z_up():
    """The height is measured along the up axis: a pole 1 tall along Z, the end moving along Y."""
    still = auto_camera(_end_moving(0.0049)[..., [0, 2, 1]], 1.0, [(0, 1)], center=0, front=X, up_axis=2)
    moving = auto_camera(_end_moving(0.0051)[..., [0, 2, 1]], 1.0, [(0, 1)], center=0, front=X, up_axis=2)
    assert still.how.startswith("fallback") and moving.how.startswith("D =")


def test_front_lateral_bar_scales_with_the_height_along_the_up_axis():
    # Z up, in centimetres: 162 tall, so hips 5e-8 apart are under the bar of 1.62e-7
    zup = standing(3)[..., [0, 2, 1]] * 100.0
    zup[:, 13] = zup[:, 9] - [5e-8, 0.0, 0.0]
    assert character_front(zup, _figure_map(), up_axis=2)[1] == "convention (+Z, or -Y when Z is up)"
    zup[:, 13] = zup[:, 9] - [2e-7, 0.0, 0.0]
    assert character_front(zup, _figure_map(), up_axis=2)[1] == "from the hips"
    # under 1 tall the bar is 1e-9 itself
    small = standing(3) * 0.3
    small[:, 13] = small[:, 9] - [1.5e-9, 0.0, 0.0]
    assert character_front(small, _figure_map())[1] == "from the hips"
    small[:, 13] = small[:, 9] - [0.5e-9, 0.0, 0.0]
    assert character_front(small, _figure_map())[1] == "convention (+Z, or -Y when Z is up)"


def test_front_needs_both_sides_of_a_pair():
    body = _figure_map(hips=False, shoulders=True)
    body.segments["left_thigh"] = Segment("left_thigh", 9, 10)      # a left hip without a right one
    assert character_front(standing(3), body)[1] == "from the shoulders"


def test_character_height_per_frame():
    positions = np.zeros((3, 2, 3))
    positions[:, 0, 1] = [0.0, 0.5, 3.0]
    positions[:, 1, 1] = [1.0, 2.0, 3.5]       # extents 1, 1.5, 0.5: the median 1
    assert character_height(positions) == 1.0


def test_camera_up_is_perpendicular_to_the_view_when_looking_almost_down():
    almost = np.array([0.0, -1.0, 1e-7]) / math.hypot(1.0, 1e-7)
    up = cam._camera_up(almost, Y, Z)
    assert abs(np.dot(up, almost)) < 1e-12 and np.linalg.norm(up) == pytest.approx(1.0)


def test_a_center_near_the_body_axis_gives_no_side():
    """A sagittal swing with the elbow 0.076 from the body's mean across (under 5 % of the
    1.62 height, 0.081): no side hint, the sign of the sum is kept."""
    positions = _turning_arm(30, X)
    positions[:, 6:9, 0] += 0.15
    body_x = positions[:, :, 0].mean()
    assert 0.07 < abs(positions[0, 7, 0] - body_x) < 0.081
    camera = auto_camera(positions, DT, R_ARM, center=7, front=Z)
    assert "the paper's sign of S" in camera.how


def test_a_projected_up_exactly_at_the_threshold_is_still_used():
    """The up vector is replaced by the character's front only when its part across
    the view is shorter than 1e-6; exactly 1e-6 is still an up."""
    from workbench.adaptation.camera import _camera_up

    direction, front = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    np.testing.assert_array_equal(_camera_up(direction, np.array([1e-6, 0.0, 5.0]), front), [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(_camera_up(direction, np.array([0.9e-6, 0.0, 5.0]), front), [0.0, 1.0, 0.0])


def test_an_up_exactly_1e_9_across_the_view_still_orients_the_picture():
    from workbench.adaptation.camera import view_basis

    right, top, forward = view_basis([0.0, 0.0, 1.0], [1e-9, 0.0, 3.0])
    np.testing.assert_array_equal(top, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(forward, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(right, np.cross(forward, top))
    with pytest.raises(ValueError, match="up is along its direction"):
        view_basis([0.0, 0.0, 1.0], [0.9e-9, 0.0, 3.0])


# ---------------------------------------------------------------- exactly on a rule's line
# Each case below puts one quantity exactly on the line a rule compares it with
# (numbers chosen so that the arithmetic is exact), so that ">" and ">=" are told apart.

def _square_swing(n_frames: int = 8) -> np.ndarray:
    """(8, 6, 3) a figure 20 tall facing +Z: a static center point at x = +1 and its
    mirror at x = -1, a foot at 0 and a head at 20, and a link from (0, 10, 0) whose
    end steps a quarter turn per frame in the y-z plane (every coordinate exact)."""
    turns = [(14.0, 0.0), (10.0, 4.0), (6.0, 0.0), (10.0, -4.0)]
    frames = []
    for index in range(n_frames):
        y, z = turns[index % 4]
        frames.append([[1.0, 10.0, 0.0], [-1.0, 10.0, 0.0], [0.0, 0.0, 0.0], [0.0, 20.0, 0.0],
                       [0.0, 10.0, 0.0], [0.0, y, z]])
    return np.array(frames)


def test_a_center_exactly_five_percent_of_the_height_across_gives_no_side_hint():
    positions = _square_swing()
    # the center point is 1.0 across from the body's mean, and 0.05 x 20 is 1.0 in floating point
    assert character_height(positions) == 20.0 and 0.05 * 20.0 == 1.0
    assert positions.reshape(-1, 3).mean(axis=0)[[0, 2]].tolist() == [0.0, 0.0]
    placement = auto_camera(positions, DT, [4, 5], center=0, distance=50.0)
    # the normal is along x (the left-right axis): no front or up rule, and at exactly
    # 5 % the side of the group does not count (it must be more than 5 %)
    assert abs(placement.direction[0]) == pytest.approx(1.0)
    assert "the paper's sign of S" in placement.how and "side of the group" not in placement.how
    # a little further across, the group's side decides
    wider = positions.copy()
    wider[:, 0, 0] = 1.5
    placement = auto_camera(wider, DT, [4, 5], center=0, distance=50.0)
    assert "camera on the side of the group" in placement.how
    assert placement.position[0] > placement.target[0]  # seen from the group's side (+x)


def _tilted_swing() -> np.ndarray:
    """(8, 4, 3) a foot at y = 0, a head at y = 1, a static center at (0, 1, 0), and
    a link from it whose end turns in the plane whose normal is (0, 0.6, -0.8)."""
    normal = np.array([0.0, 0.6, -0.8])
    e1, e2 = X, np.cross(normal, X)
    frames = []
    for index in range(8):
        angle = index * np.pi / 8
        end = np.array([0.0, 1.0, 0.0]) + 0.25 * (np.cos(angle) * e1 + np.sin(angle) * e2)
        frames.append([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], end])
    return np.array(frames)


def test_a_camera_exactly_at_the_floor_is_not_below_it():
    positions = _tilted_swing()
    # the direction before placement: the camera is put on the side the character faces (+Z)
    height = character_height(positions)
    direction, _ = view_direction(view_terms(positions, np.array([[2, 3]]), 0, 8, False,
                                             (0.005 * height * DT) * (0.1 * height)))
    if np.dot(-direction, Z) < 0:
        direction = -direction
    assert direction[1] > 0  # the camera sits below the center of view
    target_y, floor = 1.0, 0.0
    distance = 1.0 / direction[1]
    for _ in range(64):  # the distance that puts the camera exactly on the floor
        if target_y - distance * direction[1] == floor:
            break
        distance = np.nextafter(distance, np.inf if target_y - distance * direction[1] > floor else 0.0)
    assert target_y - distance * direction[1] == floor
    on_the_floor = auto_camera(positions, DT, [2, 3], center=2, distance=float(distance))
    assert "flipped to keep the camera above the floor" not in on_the_floor.how
    assert on_the_floor.position[1] == pytest.approx(0.0, abs=1e-12)
    below = auto_camera(positions, DT, [2, 3], center=2, distance=float(distance) * 1.01)
    assert "flipped to keep the camera above the floor" in below.how
    assert below.position[1] > 1.0


def test_a_lateral_exactly_at_the_tiny_length_does_not_give_the_front():
    from types import SimpleNamespace

    tiny = 1e-9 * max(1.0, 0.5)
    lateral = tiny
    for _ in range(8):  # a left-right offset whose length is exactly the tiny length
        if np.linalg.norm(np.array([lateral, 0.0, 0.0])) == tiny:
            break
        lateral = np.nextafter(lateral, 0.0 if np.linalg.norm([lateral, 0.0, 0.0]) > tiny else 1.0)
    positions = np.array([[[lateral, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.5, 0.0]]])
    assert character_height(positions) == 0.5
    body = SimpleNamespace(segments={"left_thigh": SimpleNamespace(proximal=0),
                                     "right_thigh": SimpleNamespace(proximal=1)})
    front, how = character_front(positions, body)
    assert how.startswith("convention") and front.tolist() == [0.0, 0.0, 1.0]
    positions[0, 0, 0] = 2 * tiny
    front, how = character_front(positions, body)
    assert how == "from the hips" and front == pytest.approx([0.0, 0.0, 1.0])


def test_a_swing_whose_sum_is_exactly_zero_gets_a_fixed_sign():
    # perfectly symmetric: the terms cancel to exactly 0, the principal axis is +-x;
    # the largest component is made positive whatever sign the eigensolver returns
    for terms in (np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                  np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
                  np.array([[0.0, -0.6, 0.8], [0.0, 0.6, -0.8]]),
                  # numpy's eigh gives this one's axis with its largest component negative
                  np.array([[0.1, -0.54, 0.36], [-0.1, 0.54, -0.36]])):
        direction, how = view_direction(terms)
        assert how.startswith("principal axis")
        largest = direction[np.argmax(np.abs(direction))]
        assert largest > 0
        assert abs(np.dot(direction, terms[0])) == pytest.approx(np.linalg.norm(terms[0]))
