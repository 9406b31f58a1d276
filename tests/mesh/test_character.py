"""The 16-segment character: shape, sizes, normals and local frames."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.mesh.character import build_character, segment_mesh
from workbench.motion.bodymap import SEGMENT_NAMES

from .helpers import make_body_map, make_skeleton, synthetic_case


@pytest.fixture(scope="module")
def character():
    skel, bmap, rest, _ = synthetic_case()
    return build_character(skel, bmap, rest, unit_scale=0.01)


def test_sixteen_segments_of_a_few_hundred_vertices(character):
    assert character.names == SEGMENT_NAMES
    for seg in character.segments:
        assert 100 <= len(seg.vertices) <= 1000
        assert seg.faces.max() < len(seg.vertices)
        assert seg.normals.shape == seg.vertices.shape


def test_normal_y_is_positive_on_the_proximal_half_negative_on_the_distal_half(character):
    for seg in character.segments:
        y = seg.vertices[:, 1]
        proximal = y > -seg.rest_length / 2
        assert np.all(seg.normals[proximal, 1] > 0), seg.name
        assert np.all(seg.normals[~proximal, 1] < 0), seg.name
        assert np.array_equal(seg.distal, ~proximal)
        assert proximal.sum() == (~proximal).sum()


def test_mesh_spans_its_joints_with_x_width_z_height(character):
    for seg in character.segments:
        v = seg.vertices
        assert v[:, 1].max() == pytest.approx(0.0, abs=1e-12)
        assert v[:, 1].min() == pytest.approx(-seg.rest_length)
        assert np.ptp(v[:, 0]) == pytest.approx(seg.width, rel=0.02)
        assert np.ptp(v[:, 2]) == pytest.approx(seg.height, rel=0.02)
        assert np.allclose(np.linalg.norm(seg.normals, axis=1), 1.0)


def test_faces_wind_counter_clockwise_seen_from_outside_and_close_the_surface(character):
    seg = character.segments[0]
    v, f = seg.vertices, seg.faces.astype(int)
    face_normal = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert np.all(np.einsum("ij,ij->i", face_normal, seg.normals[f].mean(axis=1)) > 0)
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge shared by two triangles: closed


def test_sizes_follow_the_bones_and_the_body(character):
    upper = character.segment("left_upper_arm")
    thigh = character.segment("left_thigh")
    chest = character.segment("chest")
    assert upper.rest_length == pytest.approx(28.0)
    assert thigh.rest_length == pytest.approx(42.0)
    assert thigh.width > upper.width  # thicker bone, thicker limb
    assert chest.width > thigh.width
    head_top, toe = 95 + 10 + 15 + 20 + 8 + 18, 95 - 5 - 42 - 40 - 6
    assert character.height == pytest.approx(head_top - toe)


def test_rest_frames_put_the_distal_joint_at_minus_length_y():
    skel, bmap, rest, _ = synthetic_case()
    ch = build_character(skel, bmap, rest)
    for k, seg in enumerate(ch.segments):
        R = ch.rest_rotations[k]
        assert np.allclose(R.T @ R, np.eye(3))
        assert np.linalg.det(R) == pytest.approx(1.0)
        tip = rest[ch.proximal[k]] + R @ np.array([0.0, -seg.rest_length, 0.0])
        assert np.allclose(tip, rest[ch.distal[k]])


def test_clear_errors():
    with pytest.raises(ValueError, match="n_rings"):
        segment_mesh("x", 1.0, 1.0, 1.0, n_rings=5)
    with pytest.raises(ValueError, match="must be > 0"):
        segment_mesh("x", 0.0, 1.0, 1.0)
    skel = make_skeleton()
    bmap = make_body_map(skel)
    with pytest.raises(ValueError, match="shape"):
        build_character(skel, bmap, np.zeros((3, 2)))
    segs = dict(bmap.segments)
    del segs["head"]
    with pytest.raises(ValueError, match="head"):
        build_character(skel, type(bmap)(segs, bmap.groups), np.zeros((len(skel.names), 3)))


def test_a_zero_end_site_continues_the_bone_before_it():
    from dataclasses import replace

    from workbench.mesh.character import NOMINAL_LENGTHS, segment_ends
    from workbench.mesh.deform import deform

    from .helpers import make_motion_positions, stretch_result

    skel = make_skeleton()
    offsets = skel.offsets.copy()
    hand_end = skel.index("LeftHand_end")
    offsets[hand_end] = 0.0
    skel = replace(skel, offsets=offsets)
    bmap = make_body_map(skel)
    from workbench.motion.kinematics import rest_positions

    ch = build_character(skel, bmap, rest_positions(skel))
    k = ch.names.index("left_hand")
    assert ch.extend_from[k] == skel.index("LeftForeArm")
    assert ch.segment("left_hand").rest_length == pytest.approx(NOMINAL_LENGTHS["hand"] * ch.height)
    positions = make_motion_positions(skel, 30)
    prox, dist = segment_ends(ch, positions)
    forearm = positions[:, skel.index("LeftHand")] - positions[:, skel.index("LeftForeArm")]
    along = np.einsum("fi,fi->f", dist[:, k] - prox[:, k], forearm) / np.linalg.norm(forearm, axis=1)
    assert np.allclose(along, ch.segment("left_hand").rest_length)  # straight on, same length
    d = deform(ch, stretch_result(positions, 1 / 30, bmap, window=(5, 25)), bmap)
    assert d.lengths[:, k].max() > 1.2 * ch.segment("left_hand").rest_length  # stretched with the arm
