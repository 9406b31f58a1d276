"""BVH reading and writing: real clips, synthetic rigs, malformed files."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import BVH_DIR, real_bvh_clips
from motion.rigs import joint_count, rig_bvh
from workbench.motion.bvh import BVHError, format_bvh, load_bvh, parse_bvh, save_bvh
from workbench.motion.kinematics import forward_kinematics, forward_kinematics_full, rest_positions

CLIPS = real_bvh_clips()


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clip_round_trip(path, tmp_path):
    motion = load_bvh(path)
    family = path.parent.name
    n_joints = len(motion.skeleton.joint_indices)
    if family == "cmu":
        assert n_joints == 31
        assert motion.fps == pytest.approx(120.0, rel=1e-3)
        assert motion.metadata["unit"] == "cmu"
    else:
        assert n_joints == 22
        assert motion.fps == pytest.approx(30.0, rel=1e-3)
        assert motion.metadata["unit"] == "cm"
        assert all(len(c) == 6 for c, end in zip(motion.skeleton.channels, motion.skeleton.is_end_site)
                   if not end)
    again = load_bvh(save_bvh(motion, tmp_path / path.name))
    assert again.skeleton.names == motion.skeleton.names
    assert again.skeleton.channels == motion.skeleton.channels
    np.testing.assert_array_equal(again.skeleton.parents, motion.skeleton.parents)
    np.testing.assert_allclose(again.skeleton.offsets, motion.skeleton.offsets, atol=1e-6)
    np.testing.assert_array_equal(again.skeleton.is_end_site, motion.skeleton.is_end_site)
    np.testing.assert_allclose(again.values, motion.values, atol=1e-6, rtol=0)
    assert again.frame_time == pytest.approx(motion.frame_time, abs=1e-9)
    assert again.unit_scale == motion.unit_scale
    # The character stands between 1.2 and 2.0 m tall once the unit is applied.
    positions = forward_kinematics(motion) * motion.unit_scale
    assert positions.shape == (motion.n_frames, motion.skeleton.n_points, 3)
    height = np.median(np.ptp(positions[..., 1], axis=1))
    assert 1.2 < height < 2.0


def test_real_data_is_present_or_skipped():
    if not BVH_DIR.exists():
        pytest.skip(f"real data not found at {BVH_DIR}")
    families = {p.parent.name for p in CLIPS}
    assert families == {"cmu", "bandai"}


@pytest.mark.parametrize("style,count", [("mixamo", 55), ("motionbuilder", 19), ("opaque", 55)])
def test_synthetic_rigs_load_and_round_trip(style, count):
    text = rig_bvh(style)
    motion = parse_bvh(text, source=f"{style}.bvh")
    assert len(motion.skeleton.joint_indices) == count == joint_count(style)
    assert motion.metadata["unit"] == "cm"
    again = parse_bvh(format_bvh(motion))
    np.testing.assert_allclose(again.values, motion.values, atol=1e-6)
    np.testing.assert_allclose(forward_kinematics(again), forward_kinematics(motion), atol=1e-6)
    if style == "mixamo":
        assert "mixamorig:LeftForeArm" in motion.skeleton.names


@pytest.mark.parametrize("scale,unit", [(1.0, "cm"), (0.01, "m"), (10.0, "mm"), (1 / 2.54, "inch")])
def test_units_detected_from_height(scale, unit):
    motion = parse_bvh(rig_bvh("motionbuilder", scale=scale))
    assert motion.metadata["unit"] == unit
    height_m = motion.metadata["height_units"] * motion.unit_scale
    assert 1.2 < height_m < 2.0


def test_unit_given_is_kept():
    motion = parse_bvh(rig_bvh("motionbuilder"), unit_scale=0.02)
    assert motion.unit_scale == 0.02 and "unit" not in motion.metadata


def test_tabs_crlf_and_sloppy_whitespace():
    text = rig_bvh("motionbuilder", n_frames=5)
    sloppy = text.replace("  ", "\t").replace("\n", "  \r\n").replace("{", "{ \t").replace("MOTION", "\r\nMOTION")
    sloppy = sloppy.replace("OFFSET", "OFFSET   ")
    a, b = parse_bvh(text), parse_bvh(sloppy)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.skeleton.offsets, b.skeleton.offsets)


def test_channel_order_and_position_channels_on_any_joint():
    # A child with its own position channels: they replace its OFFSET.
    text = """HIERARCHY
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 3 Yrotation Xposition Zrotation
  JOINT B
  {
    OFFSET 1 0 0
    CHANNELS 6 Zposition Yposition Xposition Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 2 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.1
90 5 0 7 0 3 0 0 0
0 0 90 7 0 1 0 0 0
"""
    motion = parse_bvh(text)
    positions = forward_kinematics(motion)
    # Frame 0: A at x=5, rotated +90 degrees about Y; B's translation (3, 0, 7) -> (7, 0, -3).
    np.testing.assert_allclose(positions[0, 0], [5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(positions[0, 1], [12, 0, -3], atol=1e-12)
    np.testing.assert_allclose(positions[0, 2], [12, 2, -3], atol=1e-12)
    # Frame 1: A rotated 90 about Z; B's translation (1, 0, 7) -> (0, 1, 7); end (0, 2, 0) -> (-2, 0, 0).
    np.testing.assert_allclose(positions[1, 1], [0, 1, 7], atol=1e-12)
    np.testing.assert_allclose(positions[1, 2], [-2, 1, 7], atol=1e-12)
    _, rotations = forward_kinematics_full(motion)
    assert rotations.shape == (2, 3, 3, 3)
    np.testing.assert_allclose(rest_positions(motion.skeleton)[2], [1, 2, 0])


def test_rotation_order_composes_as_listed():
    # For "Zrotation Xrotation", R = Rz Rx: a point on Y rotated 90 about X goes to Z,
    # then Rz leaves it there; the other order would send it to -X.
    def make(order):
        return f"""HIERARCHY
ROOT A
{{
  OFFSET 0 0 0
  CHANNELS 2 {order}
  End Site
  {{
    OFFSET 0 1 0
  }}
}}
MOTION
Frames: 1
Frame Time: 1
90 90
"""
    np.testing.assert_allclose(forward_kinematics(parse_bvh(make("Zrotation Xrotation")))[0, 1], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(forward_kinematics(parse_bvh(make("Xrotation Zrotation")))[0, 1], [-1, 0, 0], atol=1e-12)


def _lines(text):
    return text.splitlines()


def _line_of(text, predicate):
    return next(n for n, line in enumerate(_lines(text), start=1) if predicate(line))


def test_truncated_motion_names_the_line():
    text = rig_bvh("motionbuilder", n_frames=6)
    cut = "\n".join(_lines(text)[:-2]) + "\n"
    last_line = len(_lines(cut))
    with pytest.raises(BVHError, match=rf"clip\.bvh, line {last_line}: motion is truncated"):
        parse_bvh(cut, source="clip.bvh")


def test_truncated_hierarchy():
    text = rig_bvh("motionbuilder")
    cut = "\n".join(_lines(text)[:12])
    with pytest.raises(BVHError, match=r"line 12: file ends inside the HIERARCHY"):
        parse_bvh(cut, source="clip.bvh")


def test_wrong_value_count_names_the_line():
    text = rig_bvh("motionbuilder", n_frames=6)
    lines = _lines(text)
    motion_at = lines.index("MOTION")
    target = motion_at + 3 + 2  # the third frame, 1-based numbering below
    lines[target] = lines[target] + " 1.0"
    with pytest.raises(BVHError, match=rf"line {target + 1}: frame has \d+ values"):
        parse_bvh("\n".join(lines), source="clip.bvh")


def test_unknown_channel_names_the_line():
    text = rig_bvh("motionbuilder").replace("CHANNELS 3 Zrotation Xrotation Yrotation",
                                            "CHANNELS 3 Zrotation Wrotation Yrotation", 1)
    line = _line_of(text, lambda s: "Wrotation" in s)
    with pytest.raises(BVHError, match=rf"line {line}: unknown channel 'Wrotation' on joint 'Spine'"):
        parse_bvh(text, source="clip.bvh")


@pytest.mark.parametrize("bad", ["nan", "NaN", "inf", "1.2.3"])
def test_non_finite_or_bad_value_names_the_line(bad):
    lines = _lines(rig_bvh("motionbuilder", n_frames=4))
    target = len(lines) - 2
    words = lines[target].split()
    words[5] = bad
    lines[target] = " ".join(words)
    with pytest.raises(BVHError, match=rf"line {target + 1}: .*{bad}.*not a"):
        parse_bvh("\n".join(lines), source="clip.bvh")


def test_nan_offset_and_other_header_errors():
    text = rig_bvh("motionbuilder", n_frames=3)
    with pytest.raises(BVHError, match=r"line 4: OFFSET of 'Hips' is not a finite number"):
        parse_bvh(text.replace("OFFSET 0.000000 95.000000", "OFFSET nan 95.000000", 1))
    with pytest.raises(BVHError, match=r"'Frames:' needs a whole number"):
        parse_bvh(text.replace("Frames: 3", "Frames: three"))
    with pytest.raises(BVHError, match=r"'Frame Time:' must be between"):
        parse_bvh(text.replace("Frame Time: 0.033333", "Frame Time: 0"))
    with pytest.raises(BVHError, match=r"more frame lines"):
        parse_bvh(text.replace("Frames: 3", "Frames: 2"))
    with pytest.raises(BVHError, match=r"no MOTION section"):
        parse_bvh(text.split("MOTION")[0])
    with pytest.raises(BVHError, match=r"expected 'HIERARCHY'"):
        parse_bvh("HIERARCH\n" + text.split("\n", 1)[1])


def test_load_bvh_errors_name_the_file(tmp_path):
    path = tmp_path / "broken.bvh"
    path.write_text(rig_bvh("motionbuilder", n_frames=3).replace("Frames: 3", "Frames: 9"))
    with pytest.raises(BVHError, match="broken.bvh, line"):
        load_bvh(path)
    with pytest.raises(BVHError, match="is a directory"):
        load_bvh(tmp_path)
    with pytest.raises(FileNotFoundError):
        load_bvh(tmp_path / "missing.bvh")


def test_end_sites_kept_on_save():
    motion = parse_bvh(rig_bvh("mixamo", n_frames=3))
    text = format_bvh(motion)
    assert text.count("End Site") == int(np.sum(motion.skeleton.is_end_site))
    again = parse_bvh(text)
    np.testing.assert_allclose(forward_kinematics(again)[:, again.skeleton.is_end_site],
                               forward_kinematics(motion)[:, motion.skeleton.is_end_site], atol=1e-6)
    assert math.isclose(again.unit_scale, motion.unit_scale)


def test_units_of_a_z_up_file():
    """The same rig with Z up (the root turned 90 degrees about X) is still centimetres."""
    text = rig_bvh("motionbuilder", n_frames=6)
    lines = text.splitlines()
    at = lines.index("MOTION") + 3
    for i in range(at, len(lines)):
        words = lines[i].split()
        words[4] = f"{float(words[4]) + 90.0:.6f}"  # the root's X rotation
        lines[i] = " ".join(words)
    motion = parse_bvh("\n".join(lines))
    positions = forward_kinematics(motion)
    assert np.ptp(positions[..., 2], axis=1).max() > 2 * np.ptp(positions[..., 1], axis=1).max()
    assert motion.metadata["unit"] == "cm"
