"""The HIERARCHY section of a BVH file, keyword by keyword: what each one builds
and the error each malformed one gives (its line, its words). Every file is
written by hand; the skeletons and line numbers expected are read off the text."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.motion.bvh import BVHError, parse_bvh
from workbench.motion.skeleton import CHANNEL_NAMES

TAIL = "MOTION\nFrames: 1\nFrame Time: 0.5\n"


def words_on_lines(text: str) -> str:
    """The hierarchy with one word a line, so word n stands on line n."""
    return "\n".join(text.split()) + "\n"


def test_a_tree_reads_to_its_names_parents_offsets_channels_and_end_sites():
    text = """HIERARCHY
ROOT Hips
{
  OFFSET 1.5 -2 3e1
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 2 Yrotation Xrotation
    End Site
    {
      OFFSET 0 5 0
    }
    End Site
    {
      OFFSET 0 0 7
    }
  }
  JOINT Leg
  {
    OFFSET 4 -40 0.25
    CHANNELS 0
    JOINT Foot
    {
      OFFSET 0 -40 0
      CHANNELS 1 Zrotation
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.5
1 2 3 4 5 6 7 8 9
"""
    skeleton = parse_bvh(text, unit_scale=1.0).skeleton
    assert skeleton.names == ("Hips", "Spine", "Spine_end", "Spine_end2", "Leg", "Foot")
    np.testing.assert_array_equal(skeleton.parents, [-1, 0, 1, 1, 0, 4])
    assert skeleton.parents.dtype == np.int64
    np.testing.assert_array_equal(skeleton.offsets, [[1.5, -2, 30], [0, 10, 0], [0, 5, 0],
                                                     [0, 0, 7], [4, -40, 0.25], [0, -40, 0]])
    assert skeleton.offsets.dtype == np.float64
    assert skeleton.channels == (
        ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),
        ("Yrotation", "Xrotation"), (), (), (), ("Zrotation",))
    np.testing.assert_array_equal(skeleton.is_end_site, [False, False, True, True, False, False])
    assert skeleton.is_end_site.dtype == bool


def test_a_lone_root_is_a_skeleton_of_one_point():
    skeleton = parse_bvh("HIERARCHY\nROOT A\n{\nCHANNELS 1 Xposition\n}\n" + TAIL + "0\n",
                         unit_scale=1.0).skeleton
    assert skeleton.names == ("A",)
    assert skeleton.offsets.shape == (1, 3) and skeleton.parents.shape == (1,)


def test_keywords_and_channel_names_are_read_in_any_case():
    text = ("hierarchy\nroot A\n{\noffset 0 0 0\nchannels 3 XPOSITION yrotation ZrOtAtIoN\n"
            "joint B\n{\nOffset 0 1 0\nend site\n{\nOFFSET 0 1 0\n}\n}\n}\n"
            "motion\nFrames: 1\nFrame Time: 0.5\n1 2 3\n")
    skeleton = parse_bvh(text, unit_scale=1.0).skeleton
    assert skeleton.names == ("A", "B", "B_end")
    assert skeleton.channels == (("Xposition", "Yrotation", "Zrotation"), (), ())
    np.testing.assert_array_equal(skeleton.is_end_site, [False, False, True])


def test_six_channels_are_the_most_a_joint_may_have():
    six = " ".join(CHANNEL_NAMES)
    skeleton = parse_bvh(f"HIERARCHY\nROOT A\n{{\nCHANNELS 6 {six}\n}}\n" + TAIL + "1 2 3 4 5 6\n",
                         unit_scale=1.0).skeleton
    assert skeleton.channels == (CHANNEL_NAMES,)
    for count in ("7", "-1", "x", "1.0", "+2"):
        with pytest.raises(BVHError, match=r"^c, line 5: expected the number of channels \(0 to "
                                           rf"6\), found '{count}'$".replace("+", r"\+")):
            parse_bvh(f"HIERARCHY\nROOT A\n{{\nCHANNELS\n{count} {six}\n}}\n" + TAIL, source="c")


def test_an_unknown_channel_names_itself_the_joint_and_the_known_ones():
    text = words_on_lines("HIERARCHY ROOT A { CHANNELS 2 Xposition Wrotation }") + TAIL
    with pytest.raises(BVHError, match=r"^c, line 8: unknown channel 'Wrotation' on joint 'A' "
                                       r"\(expected one of Xposition, Yposition, Zposition, "
                                       r"Xrotation, Yrotation, Zrotation\)$"):
        parse_bvh(text, source="c")


def test_a_repeated_channel_in_another_case_is_still_repeated():
    text = "HIERARCHY\nROOT A\n{\nCHANNELS 2 Xposition xposition\n}\n" + TAIL + "1 2\n"
    with pytest.raises(BVHError, match=r"^c, line 4: repeated channel on joint 'A'$"):
        parse_bvh(text, source="c")


@pytest.mark.parametrize("text,line,expecting", [
    ("HIERARCHY ROOT A { OFFSET 0 0 0", 8, "'}' or a joint keyword"),
    ("HIERARCHY ROOT A { CHANNELS", 5, "the number of channels"),
    ("HIERARCHY ROOT A { CHANNELS 2 Xposition", 7, "a channel name"),
    ("HIERARCHY ROOT A { JOINT", 5, "a joint name"),
    ("HIERARCHY ROOT A { JOINT B", 6, "'{'"),
    ("HIERARCHY ROOT A { End", 5, "'Site'"),
    ("HIERARCHY ROOT A { End Site", 6, "'{'"),
    ("HIERARCHY ROOT A { End Site { OFFSET 0 1 0 }", 12, "'}' or a joint keyword"),
])
def test_a_hierarchy_cut_short_says_what_it_was_expecting(text, line, expecting):
    with pytest.raises(BVHError, match=rf"^c, line {line}: file ends inside the HIERARCHY section "
                                       rf"while expecting {expecting}$"):
        parse_bvh(words_on_lines(text), source="c")


def test_end_must_be_followed_by_site_and_blocks_by_braces():
    with pytest.raises(BVHError, match=r"^c, line 6: expected 'Site', found 'Sites'$"):
        parse_bvh(words_on_lines("HIERARCHY ROOT A { End Sites { }") + TAIL, source="c")
    with pytest.raises(BVHError, match=r"^c, line 7: expected '\{', found 'OFFSET'$"):
        parse_bvh(words_on_lines("HIERARCHY ROOT A { JOINT B OFFSET 0 0 0 }") + TAIL, source="c")


def test_an_unknown_keyword_names_itself_and_its_line():
    text = words_on_lines("HIERARCHY ROOT A { CHANNELS 1 Xposition ROTATION 0 }") + TAIL
    with pytest.raises(BVHError, match=r"^c, line 8: unexpected 'ROTATION' in the HIERARCHY "
                                       r"section$"):
        parse_bvh(text, source="c")


def test_a_second_root_is_refused_on_its_line():
    text = words_on_lines("HIERARCHY ROOT A { CHANNELS 1 Xposition } ROOT B { }") + TAIL
    with pytest.raises(BVHError, match=r"^c, line 9: unexpected 'ROOT' after the root joint \(a "
                                       r"second ROOT is not supported\)$"):
        parse_bvh(text, source="c")


def test_an_end_site_with_a_child_block_names_its_parent():
    text = words_on_lines("HIERARCHY ROOT A { CHANNELS 1 Xposition JOINT B { End Site { End Site")
    with pytest.raises(BVHError, match=r"^c, line 14: End Site of 'B' cannot have children$"):
        parse_bvh(text + TAIL, source="c")


def test_a_generated_end_site_name_beyond_the_length_limit_names_the_end_line():
    # "<parent>_end" is 4 characters longer than the parent's name: a parent of 252
    # characters gives an End Site name of exactly 256, one of 253 a name of 257.
    # "End" stands on line 5, "Site" on line 6.
    def rig(name):
        return f"HIERARCHY\nROOT {name}\n{{\nCHANNELS 1 Xposition\nEnd\nSite\n{{\n}}\n}}\n{TAIL}0\n"
    names = parse_bvh(rig("n" * 252), unit_scale=1.0).skeleton.names
    assert names == ("n" * 252, "n" * 252 + "_end")
    with pytest.raises(BVHError, match=r"^c, line 5: joint name 'n+'\.\.\. is longer than 256 "
                                       r"characters$"):
        parse_bvh(rig("n" * 253), source="c")
