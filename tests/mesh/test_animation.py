"""Keyframe-track arrays of the deformed character."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.mesh import character_animation
from workbench.mesh.animation import keyframes
from workbench.mesh.character import build_character
from workbench.mesh.deform import deform

from .helpers import synthetic_case


@pytest.fixture(scope="module")
def case():
    skel, bmap, rest, result = synthetic_case("right_arm", magnitude=2.5)
    character = build_character(skel, bmap, rest, unit_scale=0.01)
    d = deform(character, result, bmap)
    return character, d


def test_arrays_replay_the_deformation_as_three_js_would(case):
    character, d = case
    anim = character_animation(character, d, max_fps=None)
    assert anim.names == character.names and len(anim.times) == d.n_frames
    expected = d.world_vertices() * 0.01
    for s, seg in enumerate(anim.segments):
        K = len(anim.times)
        assert seg["positions"].shape == (K, 3) and seg["quaternions"].shape == (K, 4)
        assert seg["weights"].shape == (K, 2) and len(seg["morph_targets"]) == 2
        for key in (0, int(np.argmax(d.fade)), K - 1):
            w = seg["weights"][key]
            # three.js r97: position + sum_i w_i * (morphTarget_i - position)
            local = seg["vertices"] + sum(wi * (t - seg["vertices"]) for wi, t in
                                          zip(w, seg["morph_targets"]))
            R = Rotation.from_quat(seg["quaternions"][key]).as_matrix()
            world = local @ R.T + seg["positions"][key]
            assert np.abs(world - expected[anim.frames[key], s]).max() < 1e-4


def test_keyframes_are_thinned_keeping_both_ends(case):
    character, d = case
    assert list(keyframes(10, 1 / 120, 30)) == [0, 4, 8, 9]
    assert list(keyframes(5, 1 / 30, 30)) == [0, 1, 2, 3, 4]
    anim = character_animation(character, d, max_fps=10)
    assert anim.frames[0] == 0 and anim.frames[-1] == d.n_frames - 1
    assert np.allclose(anim.times, anim.frames * d.frame_time)
    assert anim.duration == pytest.approx((d.n_frames - 1) * d.frame_time)
    transforms, weights = anim.pose(1)
    assert set(transforms) == set(character.names) and weights["right_hand"].shape == (2,)
    with pytest.raises(ValueError, match="max_fps"):
        keyframes(10, 0.1, 0)
