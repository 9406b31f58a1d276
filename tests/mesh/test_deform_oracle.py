"""Equations 8 and 9 on one segment whose every vertex was worked out by hand.

The character is built field by field (not by ``build_character``): one bone
from joint 2 at (0, 10, 0) down to joint 3 at (0, 0, 0), hips along +x so the
body frame is the identity, a rest rotation that is the identity (the local -y
axis is the bone), and four vertices with simple normals. The expected
positions below are written out from the paper's formulas:

    proximal half:  v_xz += N_xz * MS * (L / L0) * fade * ms_unit
    distal half:    the same, and v_y -= L - L_rest
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.mesh.character import Character, SegmentMesh
from workbench.mesh.deform import deform, hierarchy_index, mesh_scale, morph_targets
from workbench.motion.bodymap import BodyMap, LimbGroup

from .helpers import FakeResult, Order

VERTICES = np.array([
    [0.0, 0.0, 0.0],      # proximal pole, N = +y
    [1.0, -2.0, 0.0],     # A: proximal half (N_y = 0), N = +x
    [0.0, -8.0, 1.0],     # B: distal half, N = (0, -0.6, 0.8)
    [0.0, -10.0, 0.0],    # distal pole, N = -y
])
NORMALS = np.array([[0, 1, 0], [1, 0, 0], [0, -0.6, 0.8], [0, -1, 0]], dtype=float)
MAGNITUDE = 3.0
MS_UNIT = 0.1


def one_bone():
    mesh = SegmentMesh("bone", VERTICES, NORMALS, np.array([[0, 1, 2], [1, 3, 2]], np.uint32),
                       rest_length=10.0, width=2.0, height=2.0)
    character = Character(
        segments=(mesh,), proximal=np.array([2]), distal=np.array([3]), parents=None,
        rest_rotations=np.eye(3)[None], hips=(0, 1), rest_body=np.eye(3), height=10.0,
        unit_scale=1.0, extend_from=np.array([-1]), extend_ratio=np.array([0.0]))
    group = LimbGroup("left_arm", 2, 3, (2, 3), ("bone",), ((2, 3),))
    return character, BodyMap(segments={}, groups={"left_arm": group})


def pose(distal):
    """Hips at (0, 0, 0) and (1, 0, 0), the bone from (0, 10, 0) to ``distal``."""
    return np.array([[0, 0, 0], [1, 0, 0], [0, 10, 0], distal], dtype=float)


def deformed(expansion=2.0):
    character, bmap = one_bone()
    # frame 0: the rest pose, no fade
    # frame 1: straight down, original length 12, exaggerated 15 (L / L0 = 1.25), fade 1
    # frame 2: along +x, original length 8, exaggerated 12 (L / L0 = 1.5), fade 0.5
    original = np.stack([pose((0, 0, 0)), pose((0, -2, 0)), pose((8, 10, 0))])
    positions = np.stack([pose((0, 0, 0)), pose((0, -5, 0)), pose((12, 10, 0))])
    result = FakeResult(original, positions, 1 / 30, Order("left_arm", MAGNITUDE), (0, 3),
                        np.array([0.0, 1.0, 0.5]))
    return character, deform(character, result, bmap, expansion, ms_unit=MS_UNIT)


def test_ratio_and_growth_by_hand():
    _, d = deformed()
    np.testing.assert_allclose(d.lengths[:, 0], [10, 15, 12])
    np.testing.assert_allclose(d.original_lengths[:, 0], [10, 12, 8])
    np.testing.assert_allclose(d.ratio[:, 0], [1.0, 1.25, 1.5])
    # MS = magnitude + 0 * F for the group's root limb; growth = fade * MS * L / L0.
    assert d.hierarchy.tolist() == [0] and d.mesh_scale.tolist() == [MAGNITUDE]
    np.testing.assert_allclose(d.growth[:, 0], [0.0, 3.75, 2.25])
    np.testing.assert_allclose(d.stretch[:, 0], [0.0, 5.0, 2.0])
    assert d.ms_unit == MS_UNIT and d.magnitude == MAGNITUDE and d.group == "left_arm"


def test_local_vertices_by_hand():
    _, d = deformed()
    local = d.local_vertices()[:, 0]
    np.testing.assert_allclose(local[0], VERTICES, atol=1e-12)      # fade 0, rest length
    # frame 1: growth 3.75 MS * 0.1 = 0.375 along N_xz; the distal half 5 further down.
    np.testing.assert_allclose(local[1], [[0, 0, 0], [1.375, -2, 0], [0, -13, 1.3], [0, -15, 0]],
                               atol=1e-12)
    # frame 2: growth 2.25 * 0.1 = 0.225; the distal half 2 further.
    np.testing.assert_allclose(local[2], [[0, 0, 0], [1.225, -2, 0], [0, -10, 1.18], [0, -12, 0]],
                               atol=1e-12)


def test_world_vertices_by_hand():
    _, d = deformed()
    world = d.world_vertices()[:, 0]
    np.testing.assert_allclose(world[1], [[0, 10, 0], [1.375, 8, 0], [0, -3, 1.3], [0, -5, 0]],
                               atol=1e-12)
    # frame 2: the bone swung from -y to +x, a quarter turn about +z: local x -> world y,
    # local -y -> world x, z stays; then moved to the proximal joint (0, 10, 0).
    np.testing.assert_allclose(world[2], [[0, 10, 0], [2, 11.225, 0], [10, 10, 1.18], [12, 10, 0]],
                               atol=1e-12)
    np.testing.assert_allclose(d.rotations[2, 0], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(d.translations[:, 0], [[0, 10, 0]] * 3)
    transforms = d.transforms[2, 0]
    np.testing.assert_allclose(transforms @ [0, -1, 0, 1], [1, 10, 0, 1], atol=1e-12)
    np.testing.assert_allclose(d.quaternions()[2, 0], [0, 0, np.sqrt(0.5), np.sqrt(0.5)],
                               atol=1e-12)


def test_morph_targets_by_hand():
    character, d = deformed()
    morphs = morph_targets(character, d)
    # Length target: the distal half moved by one rest length (10) along -y.
    np.testing.assert_allclose(morphs.length[0], [[0, 0, 0], [0, 0, 0], [0, -10, 0], [0, -10, 0]])
    # Girth target: one MS unit along N_xz.
    np.testing.assert_allclose(morphs.girth[0], [[0, 0, 0], [0.1, 0, 0], [0, 0, 0.08], [0, 0, 0]])
    # Weights: (L - L_rest) / L_rest and fade * MS * L / L0.
    np.testing.assert_allclose(morphs.weights[:, 0], [[0, 0], [0.5, 3.75], [0.2, 2.25]])
    np.testing.assert_allclose(morphs.reconstruct(character.vertices)[:, 0],
                               d.local_vertices()[:, 0], atol=1e-12)


def test_mesh_scale_by_hand():
    # A three-segment arm: i = 0, 1, 2 -> MS = B, B + F, B + 2F; outside the group 0.
    np.testing.assert_allclose(mesh_scale(np.array([0, 1, 2, -1]), 3.0, 2.0), [3, 5, 7, 0])
    np.testing.assert_allclose(mesh_scale(np.array([0, 1, 2]), 1.5, 1.2), [1.5, 2.7, 3.9])
    np.testing.assert_allclose(mesh_scale(np.array([2]), 3.0, 0.0), [3.0])
    with pytest.raises(ValueError, match="finite number >= 0, got -1"):
        mesh_scale(np.array([0]), 3.0, -1.0)
    with pytest.raises(ValueError, match="got nan"):
        mesh_scale(np.array([0]), 3.0, float("nan"))


def test_hierarchy_index_of_a_chain_without_parents():
    character, bmap = one_bone()
    assert hierarchy_index(character, bmap, "left_arm").tolist() == [0]
    with pytest.raises(ValueError, match="unknown limb group 'tail'"):
        hierarchy_index(character, bmap, "tail")
    bad = BodyMap(segments={}, groups={"left_arm": LimbGroup("left_arm", 2, 3, (2, 3),
                                                             ("bone", "wing"), ((2, 3),))})
    with pytest.raises(ValueError, match=r"unknown segment\(s\) \['wing'\]"):
        hierarchy_index(character, bad, "left_arm")


def test_expansion_does_not_touch_the_root_limb():
    _, d = deformed(expansion=3.0)
    np.testing.assert_allclose(d.growth[:, 0], [0.0, 3.75, 2.25])
    assert d.expansion == 3.0


# ---------------------------------------------------------------------------
# Segment frames against scipy's rotations: a rest rotation and a body facing
# that are not the identity.

from scipy.spatial.transform import Rotation  # noqa: E402

from workbench.mesh.deform import rotation_quaternions, segment_frames  # noqa: E402

REST = Rotation.from_euler("xyz", [20.0, 30.0, 40.0], degrees=True).as_matrix()
REST_DIRECTION = -REST[:, 1]
# Rest hips along -z: the body's side is -z, up +y, forward +x.
REST_BODY = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def turned_bone():
    mesh = SegmentMesh("bone", VERTICES, NORMALS, np.array([[0, 1, 2], [1, 3, 2]], np.uint32),
                       rest_length=10.0, width=2.0, height=2.0)
    return Character(
        segments=(mesh,), proximal=np.array([2]), distal=np.array([3]), parents=None,
        rest_rotations=REST[None], hips=(0, 1), rest_body=REST_BODY, height=10.0,
        unit_scale=1.0, extend_from=np.array([-1]), extend_ratio=np.array([0.0]))


def turned_pose(facing: Rotation, direction, length=10.0):
    """The rest hips turned by ``facing``, the bone from (0, 10, 0) along ``direction``."""
    hips = facing.apply([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    top = np.array([0.0, 10.0, 0.0])
    return np.vstack([hips, top, top + length * np.asarray(direction, dtype=float)])


def swing(a, b):
    """The smallest rotation taking unit a onto unit b, from its axis and angle."""
    axis = np.cross(a, b)
    angle = np.arctan2(np.linalg.norm(axis), np.dot(a, b))
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle)


def test_rest_frame_turns_with_the_body():
    facing = Rotation.from_euler("y", 70.0, degrees=True)
    poses = np.stack([turned_pose(Rotation.identity(), REST_DIRECTION),
                      turned_pose(facing, facing.apply(REST_DIRECTION))])
    rotations, translations, lengths = segment_frames(turned_bone(), poses)
    np.testing.assert_allclose(rotations[0, 0], REST, atol=1e-12)
    np.testing.assert_allclose(rotations[1, 0], facing.as_matrix() @ REST, atol=1e-12)
    np.testing.assert_allclose(translations[:, 0], [[0, 10, 0]] * 2)
    np.testing.assert_allclose(lengths[:, 0], [10, 10])


def test_a_swung_bone_keeps_its_twist_about_the_body():
    facing = Rotation.from_euler("y", -35.0, degrees=True)
    direction = np.array([0.6, -0.0, 0.8])
    rotations, _, _ = segment_frames(turned_bone(), turned_pose(facing, direction)[None])
    B = facing.as_matrix() @ REST_BODY
    S = swing(REST_BODY.T @ REST_DIRECTION, B.T @ direction).as_matrix()
    expected = B @ S @ REST_BODY.T @ REST
    np.testing.assert_allclose(rotations[0, 0], expected, atol=1e-12)
    np.testing.assert_allclose(-rotations[0, 0][:, 1], direction, atol=1e-12)
    # A bone 0.5 units long (or 1e-6) points the same way.
    for length in (0.5, 1e-6):
        short, _, lengths = segment_frames(turned_bone(), turned_pose(facing, direction, length)[None])
        np.testing.assert_allclose(short[0, 0], expected, atol=1e-9)
        assert lengths[0, 0] == pytest.approx(length)


def test_a_bone_opposite_its_rest_direction_turns_half_about_its_rest_x_axis():
    rotations, _, _ = segment_frames(turned_bone(), turned_pose(Rotation.identity(),
                                                                -REST_DIRECTION)[None])
    axis = REST_BODY.T @ REST[:, 0]  # the bone's rest local x, in body coordinates
    S = Rotation.from_rotvec(np.pi * axis).as_matrix()
    np.testing.assert_allclose(rotations[0, 0], REST_BODY @ S @ REST_BODY.T @ REST, atol=1e-12)


@pytest.mark.parametrize("length", [0.0, 1e-12])
def test_a_bone_of_no_length_keeps_its_rest_direction(length):
    # (up to 1e-12 units: a direction measured on it would be noise)
    pose = turned_pose(Rotation.identity(), [1.0, 0.0, 0.0], length)
    rotations, _, _ = segment_frames(turned_bone(), pose[None])
    np.testing.assert_allclose(rotations[0, 0], REST, atol=1e-12)


def test_segment_frames_says_how_many_points_it_needs():
    with pytest.raises(ValueError) as error:
        segment_frames(turned_bone(), np.zeros((2, 2, 3)))
    assert str(error.value) == "positions have 2 points; the character's body map needs 4"
    rotations, _, _ = segment_frames(turned_bone(), turned_pose(Rotation.identity(),
                                                                REST_DIRECTION)[None])
    assert rotations.shape == (1, 1, 3, 3)


def test_quaternions_against_scipy_and_sign_continuous():
    # Frames turning about an axis through 0 to 3 half turns: scipy's quaternions
    # jump sign where w crosses 0; the sequence here must not.
    angles = np.linspace(0.0, 3 * np.pi, 13)
    turns = Rotation.from_rotvec(np.outer(angles, [0.0, 0.6, 0.8]))
    for rotations in (turns.as_matrix(), turns.as_matrix()[:, None]):  # (F, 3, 3), (F, 1, 3, 3)
        q = rotation_quaternions(rotations).reshape(len(angles), 4)
        expected = np.column_stack([np.sin(angles / 2)[:, None] * [0.0, 0.6, 0.8],
                                    np.cos(angles / 2)])
        expected *= np.sign(expected[0] @ scipy_quat(turns[0]))
        np.testing.assert_allclose(q, expected, atol=1e-12)
    # Two frames, the second a flip of sign in scipy's form: continued.
    pair = Rotation.from_rotvec(np.outer([4.4, 4.6], [0.6, 0.0, 0.8])).as_matrix()
    assert Rotation.from_matrix(pair[0]).as_quat() @ Rotation.from_matrix(pair[1]).as_quat() < 0
    q = rotation_quaternions(pair)
    assert q[0] @ q[1] > 0.99
    # A single rotation (3, 3) and a half-turn exactly orthogonal to the identity.
    np.testing.assert_allclose(rotation_quaternions(np.eye(3)), [0, 0, 0, 1])
    half = np.diag([1.0, -1.0, -1.0])  # a half turn about x: quaternion (1, 0, 0, 0), w exactly 0
    q = rotation_quaternions(np.stack([np.eye(3), half]))
    np.testing.assert_array_equal(q, [[0, 0, 0, 1], scipy_quat(Rotation.from_matrix(half))])
    assert q[1, 0] == 1.0


def scipy_quat(rotation: Rotation) -> np.ndarray:
    return rotation.as_quat()


def test_vertices_and_targets_of_chosen_frames():
    character, d = deformed()
    np.testing.assert_allclose(d.world_vertices([2, 1]), d.world_vertices()[[2, 1]], atol=1e-12)
    np.testing.assert_allclose(d.world_vertices(slice(1, 3)), d.world_vertices()[1:3], atol=1e-12)
    morphs = morph_targets(character, d)
    assert morphs.names == character.names == ("bone",)
    np.testing.assert_allclose(morphs.reconstruct(character.vertices, [2]),
                               morphs.reconstruct(character.vertices)[[2]], atol=1e-12)
    np.testing.assert_allclose(morphs.reconstruct(character.vertices, [2])[0, 0],
                               [[0, 0, 0], [1.225, -2, 0], [0, -10, 1.18], [0, -12, 0]], atol=1e-12)


def test_default_ms_unit_and_the_fields_carried_over():
    character, bmap = one_bone()
    original = np.stack([pose((0, 0, 0)), pose((0, -2, 0))])
    result = FakeResult(original, original, 1 / 24, Order("left_arm", MAGNITUDE), (0, 2),
                        np.array([0.0, 1.0]))
    d = deform(character, result, bmap)
    assert d.ms_unit == pytest.approx(0.005 * 10.0)  # 0.5 % of the rest height
    assert d.frame_time == 1 / 24 and d.expansion == 2.0 and d.n_frames == 2


@pytest.mark.parametrize("fade", [[0.0, np.nan], [-0.1, 0.5], [0.5, 1.5], [0.0, 1.0 + 1e-9]])
def test_a_fade_outside_0_1_is_refused(fade):
    character, bmap = one_bone()
    original = np.stack([pose((0, 0, 0)), pose((0, -2, 0))])
    result = FakeResult(original, original, 1 / 30, Order("left_arm", MAGNITUDE), (0, 2),
                        np.array(fade))
    with pytest.raises(ValueError) as error:
        deform(character, result, bmap)
    assert str(error.value) == "result.fade must lie in [0, 1]"


def test_a_fade_of_the_wrong_length_and_an_empty_clip_are_refused():
    character, bmap = one_bone()
    original = np.stack([pose((0, 0, 0))] * 3)
    result = FakeResult(original, original, 1 / 30, Order("left_arm", MAGNITUDE), (0, 3),
                        np.zeros(4))
    with pytest.raises(ValueError) as error:
        deform(character, result, bmap)
    assert str(error.value) == "result.fade must have shape (3,), got (4,)"
    empty = FakeResult(np.zeros((0, 4, 3)), np.zeros((0, 4, 3)), 1 / 30, Order("left_arm", MAGNITUDE),
                       (0, 0), np.zeros(0))
    with pytest.raises(ValueError, match=r"positions must have shape \(F, P, 3\) with F >= 1"):
        deform(character, empty, bmap)


def test_one_frame_by_its_index_and_a_fade_given_as_integers():
    character, d = deformed()
    np.testing.assert_allclose(d.world_vertices(2), d.world_vertices()[2], atol=1e-12)
    _, bmap = one_bone()
    original = np.stack([pose((0, 0, 0)), pose((0, -2, 0))])
    result = FakeResult(original, original, 1 / 30, Order("left_arm", MAGNITUDE), (0, 2), [0, 1])
    d = deform(character, result, bmap, ms_unit=MS_UNIT)
    assert d.fade.dtype == np.float64 and d.fade.tolist() == [0.0, 1.0]
