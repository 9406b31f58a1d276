"""Exporting exaggerated positions as BVH with per-joint position channels."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SAMPLE_DATA, real_bvh_clips
from workbench.exaggeration.velocity import ExaggerationOrder, exaggerate
from workbench.motion.bodymap import body_map
from workbench.motion.bvh import load_bvh, motion_with_positions, save_exaggerated_bvh
from workbench.motion.kinematics import forward_kinematics

CLIPS = [SAMPLE_DATA / "clips" / "wave.bvh"] + real_bvh_clips()[::3]


def _read_back_error(path, names, expected, height):
    again = load_bvh(path)
    positions = forward_kinematics(again)
    index = [again.skeleton.index(n) for n in names]
    return np.abs(positions[:, index] - expected).max() / height, again


@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name)
@pytest.mark.parametrize("group", ["right_arm", "full_body"])
def test_exported_clip_reads_back_the_exaggerated_positions(path, group, tmp_path):
    motion = load_bvh(path)
    positions = forward_kinematics(motion)
    bmap = body_map(motion.skeleton, positions[0])
    result = exaggerate(positions, motion.frame_time, bmap, ExaggerationOrder(group, 3.0, 0.5, 0.8))
    assert result.frames_changed > 0
    out = save_exaggerated_bvh(motion, result.positions, tmp_path / "out.bvh")
    height = motion.metadata["height_units"]
    error, again = _read_back_error(out, motion.skeleton.names, result.positions, height)
    assert error < 1e-4
    # Every joint carries position channels before its rotations, as in the Bandai clips.
    for chans, end in zip(again.skeleton.channels, again.skeleton.is_end_site):
        assert end or chans[:3] == ("Xposition", "Yposition", "Zposition")
    assert again.unit_scale == pytest.approx(motion.unit_scale)
    # The exaggerated End Sites became joints with a zero End Site of their own.
    moved = np.abs(result.positions - positions).max(axis=(0, 2)) > 0
    group_ends = [motion.skeleton.names[p] for p in bmap.groups[group].points
                  if motion.skeleton.is_end_site[p] and moved[p]]
    assert group_ends
    for name in group_ends:
        assert not again.skeleton.is_end_site[again.skeleton.index(name)]


def test_unchanged_positions_reproduce_the_clip():
    motion = load_bvh(SAMPLE_DATA / "clips" / "walk.bvh")
    positions = forward_kinematics(motion)
    exported = motion_with_positions(motion, positions)
    assert exported.skeleton.n_points == motion.skeleton.n_points  # no End Site converted
    np.testing.assert_allclose(forward_kinematics(exported), positions, atol=1e-9)
    with pytest.raises(ValueError, match="positions must have shape"):
        motion_with_positions(motion, positions[:, :3])


def test_exported_text_has_the_shape_blender_reads(tmp_path):
    """Blender's importer (io_anim_bvh) reads 'Frames: n' and 'Frame Time: t' as exactly two and
    three words, position channels as replacing the OFFSET, and needs all three rotation channels
    whenever a joint has one."""
    motion = load_bvh(SAMPLE_DATA / "clips" / "kick.bvh")
    positions = forward_kinematics(motion)
    bmap = body_map(motion.skeleton)
    result = exaggerate(positions, motion.frame_time, bmap, ExaggerationOrder("right_leg", 3.0, 1.0, 1.0))
    text = save_exaggerated_bvh(motion, result.positions, tmp_path / "kick.bvh").read_text()
    lines = [line.split() for line in text.splitlines()]
    at = lines.index(["MOTION"])
    assert lines[at + 1][0] == "Frames:" and len(lines[at + 1]) == 2
    assert lines[at + 2][:2] == ["Frame", "Time:"] and len(lines[at + 2]) == 3
    for words in lines[:at]:
        if words[0] == "CHANNELS":
            rotations = [w for w in words[2:] if w.endswith("rotation")]
            assert int(words[1]) == len(words) - 2 and len(rotations) in (0, 3)
    assert all(len(words) == len(lines[at + 3]) for words in lines[at + 3:])
