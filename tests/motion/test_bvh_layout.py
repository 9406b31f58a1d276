"""The text the BVH writer produces, line by line, for a rig whose points are not
in the order a file lists them. The expected file is written out by hand from
the layout ``format_bvh`` documents: depth first, one tab per level, OFFSETs and
channel values with 12 significant digits, the frame time with 10, and each
frame's channels in the order the file lists the joints."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.motion.bvh import format_bvh, parse_bvh
from workbench.motion.skeleton import Motion, Skeleton

# Points in a parents-first order that is not the file's: R's children are A and B,
# A's are A_end and C, C's is D. Depth first the file lists R, A, A_end, C, D, B, B_end.
NAMES = ("R", "A", "B", "A_end", "C", "B_end", "D")
PARENTS = [-1, 0, 0, 1, 1, 2, 4]
CHANNELS = (("Xposition", "Yposition", "Zposition", "Zrotation"), ("Xrotation",),
            ("Yrotation", "Xrotation"), (), ("Zrotation",), (), ())
OFFSETS = [[1, 2, 3], [0.1 + 0.2, 0, 0], [1e-20, 0, 0], [0, 1 / 3, 0], [0, 0, -2.5],
           [0, 1, 0], [4, 0, 0]]
ENDS = [False, False, False, True, False, True, False]
# Columns in point order: R 0-3, A 4, B 5-6, C 7. The file order is R, A, C, B.
VALUES = [[1 / 3, 2, -3, 1234567.123456789, 5, 6, 7, 8],
          [0.5, -0.25, 1e-7, -1e-300, 90, -180, 45, 2 / 3]]

EXPECTED = """HIERARCHY
ROOT R
{
\tOFFSET 1 2 3
\tCHANNELS 4 Xposition Yposition Zposition Zrotation
\tJOINT A
\t{
\t\tOFFSET 0.3 0 0
\t\tCHANNELS 1 Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 0.333333333333 0
\t\t}
\t\tJOINT C
\t\t{
\t\t\tOFFSET 0 0 -2.5
\t\t\tCHANNELS 1 Zrotation
\t\t\tJOINT D
\t\t\t{
\t\t\t\tOFFSET 4 0 0
\t\t\t}
\t\t}
\t}
\tJOINT B
\t{
\t\tOFFSET 1e-20 0 0
\t\tCHANNELS 2 Yrotation Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.03333333333
0.333333333333 2 -3 1234567.12346 5 8 6 7
0.5 -0.25 1e-07 -1e-300 90 0.666666666667 -180 45
"""


def rig_motion(names=NAMES, parents=PARENTS, values=VALUES) -> Motion:
    skeleton = Skeleton(names=tuple(names), parents=np.array(parents, dtype=np.int64),
                        offsets=np.array(OFFSETS, dtype=np.float64), channels=CHANNELS,
                        is_end_site=np.array(ENDS))
    return Motion(skeleton=skeleton, values=np.array(values, dtype=np.float64),
                  frame_time=1 / 30, unit_scale=1.0)


def test_the_written_file_is_the_hand_written_one_line_by_line():
    text = format_bvh(rig_motion())
    assert text.splitlines() == EXPECTED.splitlines()
    assert text == EXPECTED  # one line end after the last frame, none doubled


def test_the_written_file_reads_back_to_the_same_joints_in_file_order():
    again = parse_bvh(format_bvh(rig_motion()), unit_scale=1.0)
    order = [0, 1, 3, 4, 6, 2, 5]  # the file's order of the points above
    assert again.skeleton.names == tuple(NAMES[k] for k in order)
    np.testing.assert_array_equal(again.skeleton.parents, [-1, 0, 1, 1, 3, 0, 5])
    np.testing.assert_array_equal(again.skeleton.is_end_site, [ENDS[k] for k in order])
    assert again.skeleton.channels == tuple(CHANNELS[k] for k in order)
    np.testing.assert_allclose(again.values, np.array(VALUES)[:, [0, 1, 2, 3, 4, 7, 5, 6]],
                               rtol=1e-11, atol=0)


def test_integer_values_are_written_as_numbers():
    motion = Motion(skeleton=rig_motion().skeleton, values=np.array([[1, 2, 3, 4, 5, 6, 7, 8]]),
                    frame_time=0.5)
    assert format_bvh(motion).splitlines()[-3:] == ["Frames: 1", "Frame Time: 0.5",
                                                    "1 2 3 4 5 8 6 7"]


@pytest.mark.parametrize("parents,count", [([-1, 0, -1, 1, 1, 2, 4], 2),
                                           ([6, 0, 0, 1, 1, 2, 4], 0)])
def test_a_skeleton_without_exactly_one_root_is_refused_with_the_count(parents, count):
    with pytest.raises(ValueError, match=rf"^a BVH file needs exactly one root, this skeleton "
                                         rf"has {count}$"):
        format_bvh(rig_motion(parents=parents))
