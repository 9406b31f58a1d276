"""The paper's mesh deformation (equations 8-9) and its morph-target form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from workbench.mesh.character import build_character
from workbench.mesh.deform import (
    MS_UNIT_FRACTION, deform, hierarchy_index, mesh_scale, morph_targets,
)

from tests.motion.randomrigs import frame_times, seeds, smooth_values
from workbench.motion.kinematics import forward_kinematics_values, rest_positions
from workbench.motion.skeleton import Skeleton

from .helpers import FakeResult, make_body_map, make_skeleton, stretch_result, synthetic_case


@pytest.fixture(scope="module")
def case():
    skel, bmap, rest, result = synthetic_case("left_arm", magnitude=3.0)
    character = build_character(skel, bmap, rest, unit_scale=0.01)
    return character, bmap, result, deform(character, result, bmap, expansion=2.0)


def _idx(character, name):
    return character.names.index(name)


def test_no_exaggeration_means_no_change(case):
    character, bmap, result, _ = case
    still = FakeResult(result.original, result.original.copy(), result.frame_time, result.order,
                       result.window, np.zeros(len(result.fade)))
    d = deform(character, still, bmap)
    local = d.local_vertices()
    # segments whose joints keep their distance in the original motion keep the rest mesh
    rigid = np.ptp(d.original_lengths, axis=0) < 1e-9
    # the head (Neck -> Head -> Head_end) and the feet (Foot -> Toe -> Toe_end) bend
    assert [character.names[k] for k in np.flatnonzero(~rigid)] == ["head", "left_foot",
                                                                   "right_foot"]
    assert np.allclose(local[:, rigid], character.vertices[rigid][None], rtol=0, atol=1e-9)
    # the bending ones only follow their joints (the distal half along the bone), never grow
    for k in np.flatnonzero(~rigid):
        assert np.array_equal(local[:, k][..., [0, 2]],
                              np.broadcast_to(character.vertices[k][:, [0, 2]],
                                              local[:, k][..., [0, 2]].shape))
    assert np.all(d.growth == 0)
    # frames outside the window of a real exaggeration are untouched as well
    _, _, _, dd = case
    outside = np.flatnonzero(result.fade == 0)
    assert len(outside) > 10
    assert np.allclose(dd.local_vertices(outside)[:, rigid], character.vertices[rigid][None],
                       atol=1e-9)


def test_each_segment_spans_its_joints_in_every_frame(case):
    character, bmap, result, d = case
    world = d.world_vertices()
    first, last = 0, world.shape[2] - 1  # the proximal and distal poles
    assert np.allclose(world[:, :, first], result.positions[:, character.proximal], atol=1e-9)
    assert np.allclose(world[:, :, last], result.positions[:, character.distal], atol=1e-9)
    # the arm really changes length inside the window
    k = _idx(character, "left_forearm")
    assert d.lengths[:, k].max() > 1.3 * character.rest_lengths[k]


def test_rotations_are_proper_and_continuous(case):
    _, _, _, d = case
    R = d.rotations
    assert np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(R), 1.0)
    q = d.quaternions()
    assert np.allclose(np.linalg.norm(q, axis=-1), 1.0)
    assert np.einsum("fsi,fsi->fs", q[1:], q[:-1]).min() > 0.9  # smooth motion, no flips


def test_mesh_scale_is_equation_8(case):
    character, bmap, _, d = case
    arm = [_idx(character, n) for n in ("left_upper_arm", "left_forearm", "left_hand")]
    assert list(d.hierarchy[arm]) == [0, 1, 2]
    assert list(d.mesh_scale[arm]) == [3.0, 5.0, 7.0]
    others = np.setdiff1d(np.arange(16), arm)
    assert np.all(d.hierarchy[others] == -1) and np.all(d.mesh_scale[others] == 0)
    legs = hierarchy_index(character, bmap, "both_legs")
    for side in ("left", "right"):
        assert [legs[_idx(character, f"{side}_{p}")] for p in ("thigh", "shin", "foot")] == [0, 1, 2]
    full = hierarchy_index(character, bmap, "full_body")
    assert full[_idx(character, "pelvis")] == 0
    assert full[_idx(character, "left_hand")] > full[_idx(character, "left_forearm")] > \
        full[_idx(character, "left_upper_arm")] > full[_idx(character, "chest")]
    assert np.array_equal(mesh_scale(np.array([-1, 0, 2]), 1.5, 1.2), [0.0, 1.5, 3.9])
    with pytest.raises(ValueError, match="expansion"):
        mesh_scale(np.array([0]), 3.0, -1.0)
    with pytest.raises(ValueError, match="unknown limb group 'tail'"):
        hierarchy_index(character, bmap, "tail")


def test_hierarchy_from_chains_matches_the_skeleton(case):
    character, bmap, _, _ = case
    from dataclasses import replace
    no_parents = replace(character, parents=None)
    for group in ("left_arm", "both_legs", "full_body", "upper_body"):
        assert np.array_equal(hierarchy_index(no_parents, bmap, group),
                              hierarchy_index(character, bmap, group)), group


def _xz_growth(d, character, frame):
    local = d.local_vertices([frame])[0]
    return np.linalg.norm((local - character.vertices)[..., [0, 2]], axis=-1).max(axis=1)


def test_growth_increases_along_the_group_hierarchy(case):
    character, _, result, d = case
    peak = int(np.argmax(result.fade))
    growth = _xz_growth(d, character, peak)
    arm = [_idx(character, n) for n in ("left_upper_arm", "left_forearm", "left_hand")]
    assert growth[arm[0]] < growth[arm[1]] < growth[arm[2]]
    unit = MS_UNIT_FRACTION * character.height
    # equation 9 at the equator (|N_xz| ~ 1): MS * ratio * fade MS units
    for k in arm:
        expected = d.mesh_scale[k] * d.ratio[peak, k] * result.fade[peak] * unit
        assert growth[k] == pytest.approx(expected, rel=0.02)
    # only the group's limbs grow; magnitude 3 and F = 2 thicken the upper arm clearly
    assert np.all(growth[np.setdiff1d(np.arange(16), arm)] == 0)
    upper = character.segment("left_upper_arm")
    assert 2 * growth[arm[0]] > 0.3 * upper.width


def test_growth_follows_fade_and_expansion(case):
    character, bmap, result, d = case
    k = _idx(character, "left_hand")
    g = d.growth[:, k]
    assert np.allclose(g, result.fade * 7.0 * d.ratio[:, k])
    wider = deform(character, result, bmap, expansion=3.3)
    assert np.all(wider.growth[:, k] >= g) and wider.growth[:, k].max() > g.max()


def test_morph_targets_reproduce_the_direct_deformation(case):
    character, _, _, d = case
    morph = morph_targets(character, d)
    assert morph.weights.shape == (d.n_frames, 16, 2)
    assert morph.length.shape == morph.girth.shape == character.vertices.shape
    direct = d.local_vertices()
    rebuilt = morph.reconstruct(character.vertices)
    assert np.abs(rebuilt - direct).max() < 1e-5
    # the targets do not depend on the order: only the weights do
    assert np.all(morph.length[:, :, [0, 2]] == 0)
    assert np.all(morph.girth[..., 1] == 0)


def test_bad_results_are_refused(case):
    character, bmap, result, _ = case
    bad = FakeResult(result.original, result.positions, result.frame_time, result.order,
                     result.window, result.fade[:-1])
    with pytest.raises(ValueError, match="fade"):
        deform(character, bad, bmap)
    bad = FakeResult(result.original, result.positions[:, :3], result.frame_time, result.order,
                     result.window, result.fade)
    with pytest.raises(ValueError, match="original"):
        deform(character, bad, bmap)


@given(seed=seeds, n_frames=st.integers(3, 120), frame_time=frame_times,
       group=st.sampled_from(["left_arm", "right_arm", "left_leg", "right_leg", "upper_body",
                              "head", "both_legs", "full_body"]),
       magnitude=st.floats(0.5, 5.0), expansion=st.floats(1.2, 3.3))
def test_properties_on_random_bone_lengths_channel_orders_and_clips(
        seed, n_frames, frame_time, group, magnitude, expansion):
    # The humanoid's bones each 0.5 .. 1.6 times their length, every joint's rotation
    # channels in a random order, any clip length and frame rate.
    rng = np.random.default_rng(seed)
    base = make_skeleton()
    orders = [tuple(rng.permutation(["Xrotation", "Yrotation", "Zrotation"])) for _ in base.names]
    channels = tuple(() if end else (c[:3] + o if i == 0 else o)
                     for i, (end, c, o) in enumerate(zip(base.is_end_site, base.channels, orders)))
    skeleton = Skeleton(names=base.names, parents=base.parents,
                        offsets=base.offsets * rng.uniform(0.5, 1.6, (len(base.names), 1)),
                        channels=channels, is_end_site=base.is_end_site)
    bmap = make_body_map(skeleton)
    original = forward_kinematics_values(skeleton, smooth_values(rng, skeleton, n_frames,
                                                                 frame_time, max_degrees=25))
    first = int(rng.integers(0, max(1, n_frames - 2)))
    result = stretch_result(original, frame_time, bmap, group, magnitude,
                            window=(first, min(n_frames, first + 3 + int(rng.integers(n_frames)))),
                            amount=float(rng.uniform(-0.3, 0.8)))
    character = build_character(skeleton, bmap, rest_positions(skeleton), unit_scale=0.01)
    d = deform(character, result, bmap, expansion=expansion)
    world = d.world_vertices()
    # Every segment spans its joints in every frame, and its rotations are proper.
    np.testing.assert_allclose(world[:, :, 0], result.positions[:, character.proximal], atol=1e-8)
    np.testing.assert_allclose(world[:, :, -1], result.positions[:, character.distal], atol=1e-8)
    np.testing.assert_allclose(np.linalg.det(d.rotations), 1.0, atol=1e-9)
    # Where the fade is 0 nothing grows; segments outside the group never grow.
    still = result.fade == 0
    np.testing.assert_array_equal(d.growth[still], 0.0)
    outside = d.hierarchy < 0
    np.testing.assert_array_equal(d.growth[:, outside], 0.0)
    np.testing.assert_allclose(d.local_vertices()[:, outside][..., [0, 2]],
                               np.broadcast_to(character.vertices[outside][..., [0, 2]],
                                               (n_frames,) + character.vertices[outside][..., [0, 2]].shape),
                               atol=1e-12)
    # Inside, the girth grows with MS_i * L / L0 * fade (equation 9), never negative.
    assert np.all(d.growth >= 0)
