"""Export with position channels on a five-point rig, point by point: which End
Sites become joints, what the exported skeleton holds, and that the exported
clip puts every point where it was asked to (the invariant of
``motion_with_positions``), with rotations that make the local translations
non-integer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.motion.bvh import load_bvh, motion_with_positions, parse_bvh, save_exaggerated_bvh
from workbench.motion.kinematics import forward_kinematics

POSITIONS = ("Xposition", "Yposition", "Zposition")


def rig(extra: str = "") -> str:
    """A (root, moves and turns about Z) with B (turns) and C (no channels), each
    ending in an End Site; points in file order A, B, B_end, C, C_end[, extra]."""
    return f"""HIERARCHY
ROOT A
{{
  OFFSET 0 0 0
  CHANNELS 4 Xposition Yposition Zposition Zrotation
  JOINT B
  {{
    OFFSET 1 0 0
    CHANNELS 1 Zrotation
    End Site
    {{
      OFFSET 1 0 0
    }}
  }}
  JOINT C
  {{
    OFFSET 0 1 0
    End Site
    {{
      OFFSET 0 1 0
    }}
  }}
{extra}}}
MOTION
Frames: 2
Frame Time: 0.04
0 0 0 30 0
1 2 0 30 45
"""


def assert_reproduces(exported, names, positions):
    fk = forward_kinematics(exported)
    index = [exported.skeleton.index(name) for name in names]
    np.testing.assert_allclose(fk[:, index], positions, atol=1e-9, rtol=0)


def test_only_the_moved_end_site_becomes_a_joint():
    motion = parse_bvh(rig().replace("OFFSET 0 1 0", "OFFSET 0 85 0"), source="rig.bvh")
    # Detected unit: C and C_end stand 85 and 170 units from A, turned 30 degrees with A,
    # so the clip spans 170 cos 30 = 147.2 units along Y: 1.7 m / 147.2 snaps to 1 cm.
    assert motion.metadata["height_units"] == pytest.approx(170 * math.cos(math.pi / 6))
    assert motion.metadata["unit"] == "cm" and motion.unit_scale == 0.01
    positions = forward_kinematics(motion)
    positions[1, 2, 0] += 0.5  # B_end moves half a unit in the second frame only
    exported = motion_with_positions(motion, positions)
    skeleton = exported.skeleton
    assert skeleton.names == ("A", "B", "B_end", "B_end_end", "C", "C_end")
    np.testing.assert_array_equal(skeleton.parents, [-1, 0, 1, 2, 0, 4])
    np.testing.assert_array_equal(skeleton.is_end_site, [False, False, False, True, False, True])
    assert skeleton.is_end_site.dtype == bool
    assert skeleton.channels == (POSITIONS + ("Zrotation",), POSITIONS + ("Zrotation",),
                                 POSITIONS, (), POSITIONS, ())
    np.testing.assert_array_equal(skeleton.offsets[3], [0, 0, 0])
    assert exported.values.shape == (2, 4 + 4 + 3 + 3)
    assert_reproduces(exported, motion.skeleton.names, positions)
    # The clip's own unit, source, frame time and metadata travel with the export.
    assert exported.unit_scale == 0.01 and exported.source == "rig.bvh"
    assert exported.frame_time == 0.04
    assert exported.metadata == {**motion.metadata, "exported_positions": True}
    assert set(exported.metadata) == {"unit", "height_units", "exported_positions"}


def test_integer_positions_are_not_truncated():
    # A turns 30 degrees, so every child's translation in A's frame is irrational.
    motion = parse_bvh(rig(), unit_scale=1.0)
    target = np.rint(forward_kinematics(motion) * 3).astype(np.int64)
    exported = motion_with_positions(motion, target.tolist())
    assert_reproduces(exported, motion.skeleton.names, target)


def test_a_wrong_shape_is_refused_with_both_shapes():
    motion = parse_bvh(rig(), unit_scale=1.0)
    with pytest.raises(ValueError, match=r"positions must have shape \(2, 5, 3\), got \(2, 4, 3\)"):
        motion_with_positions(motion, np.zeros((2, 4, 3)))


def test_the_new_end_site_name_avoids_a_later_joint_of_that_name():
    # A joint listed after B is already called "B_end_end": the converted End Site's
    # own End Site must take another name, and the clip must still be reproduced.
    later = "  JOINT B_end_end\n  {\n    OFFSET 0 0 1\n    End Site\n    {\n      OFFSET 0 0 1\n    }\n  }\n"
    motion = parse_bvh(rig(later), unit_scale=1.0)
    positions = forward_kinematics(motion)
    positions[:, 2] += [0.0, 0.25, 0.0]
    exported = motion_with_positions(motion, positions)
    names = exported.skeleton.names
    assert len(set(names)) == len(names)
    assert names[names.index("B_end") + 1] == "B_end_end_"
    assert_reproduces(exported, motion.skeleton.names, positions)


def test_saved_export_converts_exactly_the_points_asked_for(tmp_path):
    motion = parse_bvh(rig(), unit_scale=1.0)
    positions = forward_kinematics(motion)
    positions[:, 1, 1] -= 0.5  # B drops; its End Site stays where it was
    out = save_exaggerated_bvh(motion, positions, tmp_path / "out.bvh", points=[4])
    assert out == tmp_path / "out.bvh"
    again = load_bvh(out, unit_scale=1.0)
    # C_end, asked for although it did not move, is now a joint; B_end, not asked for, is not.
    assert again.skeleton.names == ("A", "B", "B_end", "C", "C_end", "C_end_end")
    assert_reproduces(again, ("A", "B", "C", "C_end"), positions[:, [0, 1, 3, 4]])
    default = load_bvh(save_exaggerated_bvh(motion, positions, tmp_path / "default.bvh"),
                       unit_scale=1.0)
    assert default.skeleton.names == motion.skeleton.names
    assert_reproduces(default, ("A", "B", "C", "C_end"), positions[:, [0, 1, 3, 4]])
