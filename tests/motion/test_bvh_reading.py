"""BVH reading at its edges: each file below is written by hand, and the
expected error (its line, its words) or value is read off the text."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.motion import bvh
from workbench.motion.bvh import BVHError, load_bvh, parse_bvh


def one_joint(rows, channels="Xposition", frames=None, tail="\n") -> str:
    """A root with the given channels and an End Site; lines 1-9 hierarchy, 10 MOTION."""
    count = len(channels.split())
    text = (f"HIERARCHY\nROOT A\n{{\nOFFSET 0 0 0\nCHANNELS {count} {channels}\n"
            f"End Site\n{{\nOFFSET 0 1 0\n}}\n}}\nMOTION\n"
            f"Frames: {len(rows) if frames is None else frames}\nFrame Time: 0.5")
    return text + "".join("\n" + row for row in rows) + tail


def test_values_at_the_limit_are_read_and_beyond_it_name_their_column():
    limit = bvh.MAX_ABS_VALUE
    motion = parse_bvh(one_joint([f"{limit:g} {-limit:g} 1"], "Xposition Yposition Zposition"),
                       unit_scale=1.0)
    np.testing.assert_array_equal(motion.values, [[limit, -limit, 1.0]])
    with pytest.raises(BVHError, match=r"clip\.bvh, line 14: value 3 \('2e\+07'\)"):
        parse_bvh(one_joint([f"{limit:g} 0 2e+07"], "Xposition Yposition Zposition"),
                  source="clip.bvh")


def test_a_text_ending_at_frame_time_is_refused_by_its_size():
    # 'Frames: 1' of one channel needs at least two characters ("0\n"); none follow.
    with pytest.raises(BVHError, match=r"line 12: 'Frames: 1' of 1 channels needs at least 2 "
                                       r"characters, the file has 0 after 'Frame Time:'"):
        parse_bvh(one_joint([], frames=1, tail="\n"))
    # One character without its line end is enough to be read.
    motion = parse_bvh(one_joint(["7"], tail=""), unit_scale=1.0)
    np.testing.assert_array_equal(motion.values, [[7.0]])


def test_a_colon_in_the_frame_count_is_a_bad_count():
    with pytest.raises(BVHError, match=r"line 12: 'Frames:' needs a whole number, found '2:5'"):
        parse_bvh(one_joint(["0", "0"], frames="2:5"))


def test_a_repeated_channel_names_the_channels_line():
    text = one_joint(["0 0"], "Xrotation Xrotation").replace("Xrotation Xrotation",
                                                             "\nXrotation\nXrotation")
    with pytest.raises(BVHError, match=r"^clip\.bvh, line 5: repeated channel on joint 'A'"):
        parse_bvh(text, source="clip.bvh")


def test_load_bvh_names_the_kind_of_file_and_keeps_the_unit_given(tmp_path):
    path = tmp_path / "clip.bvh"
    path.write_text(one_joint(["1", "2"]))
    motion = load_bvh(path, unit_scale=0.02)
    assert motion.unit_scale == 0.02 and motion.source == str(path)
    with pytest.raises(BVHError, match=r"not a regular file .*not a BVH file"):
        load_bvh("/dev/zero")
    big = tmp_path / "big.bvh"
    with big.open("wb") as stream:
        stream.truncate(bvh.MAX_FILE_BYTES + 1)
    with pytest.raises(BVHError, match=r"a BVH file is at most"):
        load_bvh(big)


def test_bytes_that_are_not_utf8_are_replaced_not_fatal(tmp_path):
    path = tmp_path / "latin1.bvh"
    path.write_bytes(one_joint(["1"]).replace("ROOT A", "ROOT A\xe9").encode("latin-1"))
    motion = load_bvh(path, unit_scale=1.0)
    assert motion.skeleton.names[0] == "A\ufffd"


@pytest.mark.parametrize("line_end", ["\r\n", "\r"])
def test_crlf_and_cr_line_ends_read_like_lf(line_end):
    text = one_joint(["1 2", "3 4"], "Xposition Zrotation")
    expected = parse_bvh(text, unit_scale=1.0)
    motion = parse_bvh(text.replace("\n", line_end), unit_scale=1.0)
    np.testing.assert_array_equal(motion.values, [[1, 2], [3, 4]])
    np.testing.assert_array_equal(motion.values, expected.values)
    assert motion.skeleton.names == ("A", "A_end")


def test_a_misspelt_header_names_the_key_and_the_line():
    text = one_joint(["0"]).replace("Frames: 1", "Frame: 1")
    with pytest.raises(BVHError, match=r"clip\.bvh, line 12: expected 'Frames:', found 'Frame: 1'"):
        parse_bvh(text, source="clip.bvh")


def test_save_bvh_names_the_kind_of_file_it_refuses_to_write(tmp_path):
    motion = parse_bvh(one_joint(["0"]), unit_scale=1.0)
    with pytest.raises(ValueError, match=r"the BVH file"):
        bvh.save_bvh(motion, tmp_path)


def test_a_leading_blank_line_an_indented_motion_and_a_tab_after_it_are_read():
    text = one_joint(["1", "2"])
    expected = parse_bvh(text, unit_scale=1.0).values
    for variant in ("\n" + text, text.replace("MOTION\n", "\t  MOTION\n"),
                    text.replace("MOTION\n", "MOTION\t\n")):
        np.testing.assert_array_equal(parse_bvh(variant, unit_scale=1.0).values, expected)


def test_a_name_that_starts_with_motion_is_a_name():
    text = one_joint(["0"]).replace("ROOT A", "ROOT\nMotionless")
    assert parse_bvh(text, unit_scale=1.0).skeleton.names == ("Motionless", "Motionless_end")


def test_an_empty_file_ends_on_line_one():
    with pytest.raises(BVHError, match=r"^empty\.bvh, line 1: file ends inside the HIERARCHY "
                                       r"section while expecting 'HIERARCHY'"):
        parse_bvh("", source="empty.bvh")


def test_the_hierarchy_may_hold_exactly_the_limit_of_words():
    # 20 words of a one-joint hierarchy (HIERARCHY ROOT A { OFFSET 0 0 0 CHANNELS 1
    # Xposition End Site { OFFSET 0 1 0 } }) and repeated OFFSETs of 4 words each,
    # one word a line, so word n stands on line n.
    limit = bvh.MAX_HIERARCHY_TOKENS
    assert (limit - 20) % 4 == 0
    def padded(extra_offsets):
        head, motion = one_joint(["0"]).split("MOTION")
        head = head.replace("OFFSET 0 0 0\n", "OFFSET 0 0 0\n" * (1 + extra_offsets), 1)
        return "\n".join(head.split()) + "\nMOTION" + motion
    exact = padded((limit - 20) // 4)
    assert len(exact.split("MOTION")[0].split()) == limit
    assert parse_bvh(exact, unit_scale=1.0).values.shape == (1, 1)
    with pytest.raises(BVHError, match=rf"^<string>, line {limit + 1}: the HIERARCHY section is "
                                       rf"longer than {limit} words"):
        parse_bvh(padded((limit - 20) // 4 + 1), unit_scale=1.0)


def test_a_missing_brace_names_what_was_found():
    text = one_joint(["0"]).replace("ROOT A\n{\n", "ROOT A\n", 1)
    with pytest.raises(BVHError, match=r"^<string>, line 3: expected '\{', found 'OFFSET'"):
        parse_bvh(text)


def test_a_bad_or_missing_offset_number_names_the_joint():
    text = one_joint(["0"]).replace("OFFSET 0 1 0", "OFFSET 0 one 0")
    with pytest.raises(BVHError, match=r"^<string>, line 8: expected a number for OFFSET of "
                                       r"'A_end', found 'one'"):
        parse_bvh(text)
    cut = one_joint(["0"]).split("OFFSET 0 1 0")[0] + "OFFSET 0 1"
    with pytest.raises(BVHError, match=r"line 8: file ends inside the HIERARCHY section while "
                                       r"expecting OFFSET of 'A_end'"):
        parse_bvh(cut)


def test_offsets_at_the_limit_are_read_and_non_finite_ones_quoted():
    limit = bvh.MAX_ABS_VALUE
    text = one_joint(["0"]).replace("OFFSET 0 1 0", f"OFFSET 0 {limit:g} 0")
    assert parse_bvh(text, unit_scale=1.0).skeleton.offsets[1, 1] == limit
    with pytest.raises(BVHError, match=r"line 8: OFFSET of 'A_end' is not a finite number \('inf'\)"):
        parse_bvh(one_joint(["0"]).replace("OFFSET 0 1 0", "OFFSET 0 inf 0"))


def test_exactly_the_limit_of_points_is_read_and_one_more_names_its_end_keyword():
    # A root with n End Sites, "End" and "Site" on lines of their own: block i starts
    # on line 6 + 5 i.
    def root_with_ends(n):
        return ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n"
                + "End\nSite\n{\nOFFSET 0 1 0\n}\n" * n + "}\nMOTION\nFrames: 1\nFrame Time: 0.5\n0\n")
    limit = bvh.MAX_POINTS
    motion = parse_bvh(root_with_ends(limit - 1), unit_scale=1.0)
    assert motion.skeleton.n_points == limit
    assert motion.skeleton.names[-1] == f"A_end{limit - 1}"
    with pytest.raises(BVHError, match=rf"^<string>, line {6 + 5 * (limit - 1)}: more than {limit} "
                                       r"joints and End Sites"):
        parse_bvh(root_with_ends(limit), unit_scale=1.0)


def test_names_up_to_the_length_limit_are_read_and_repeated_names_refused():
    limit = bvh.MAX_NAME_LENGTH
    longest = "n" * limit
    motion = parse_bvh(one_joint(["0"]).replace("ROOT A", f"ROOT {longest}")
                       .replace("End Site\n{\nOFFSET 0 1 0\n}\n", ""), unit_scale=1.0)
    assert motion.skeleton.names == (longest,)
    with pytest.raises(BVHError, match=rf"^<string>, line 2: joint name 'n+'\.\.\. is longer than "
                                       rf"{limit} characters"):
        parse_bvh(one_joint(["0"]).replace("ROOT A", f"ROOT {longest}n"))
    twice = one_joint(["0"]).replace("End Site\n{\nOFFSET 0 1 0\n}\n",
                                     "JOINT B\n{\nOFFSET 0 1 0\n}\nJOINT B\n{\nOFFSET 0 2 0\n}\n")
    with pytest.raises(BVHError, match=r"^<string>, line 10: joint name 'B' appears twice"):
        parse_bvh(twice)


def test_a_point_without_offset_sits_on_its_parent():
    motion = parse_bvh(one_joint(["0"]).replace("OFFSET 0 1 0\n", ""), unit_scale=1.0)
    np.testing.assert_array_equal(motion.skeleton.offsets, [[0, 0, 0], [0, 0, 0]])


def test_an_end_site_name_taken_by_a_joint_gets_the_next_number():
    # Joint "A_end" is listed before A's End Site, which therefore becomes "A_end2",
    # and A's second End Site "A_end3".
    text = one_joint(["0"]).replace(
        "End Site\n{\nOFFSET 0 1 0\n}\n",
        "JOINT A_end\n{\nOFFSET 1 0 0\n}\nEnd Site\n{\nOFFSET 0 1 0\n}\nEnd Site\n{\nOFFSET 0 2 0\n}\n")
    motion = parse_bvh(text, unit_scale=1.0)
    assert motion.skeleton.names == ("A", "A_end", "A_end2", "A_end3")
    np.testing.assert_array_equal(motion.skeleton.is_end_site, [False, False, True, True])


def test_a_hierarchy_without_root_says_what_it_expected():
    with pytest.raises(BVHError, match=r"^<string>, line 1: file ends inside the HIERARCHY section "
                                       r"while expecting ROOT$"):
        parse_bvh("HIERARCHY\n")
    with pytest.raises(BVHError, match=r"^<string>, line 2: expected ROOT, found 'JOINT'"):
        parse_bvh("HIERARCHY\nJOINT A\n")
    with pytest.raises(BVHError, match=r"line 2: file ends inside the HIERARCHY section "
                                       r"while expecting the root's name$"):
        parse_bvh("HIERARCHY\nROOT\n")


def test_crlf_errors_name_the_line_as_an_editor_shows_it():
    text = one_joint(["0", "x"]).replace("\n", "\r\n")
    with pytest.raises(BVHError, match=r"^<string>, line 15: 'x' is not a number"):
        parse_bvh(text)


def test_the_root_has_parent_minus_one_and_end_sites_take_no_channels_nor_children():
    motion = parse_bvh(one_joint(["0"]), unit_scale=1.0)
    np.testing.assert_array_equal(motion.skeleton.parents, [-1, 0])
    with pytest.raises(BVHError, match=r"^<string>, line 9: End Site of 'A' cannot have CHANNELS"):
        parse_bvh(one_joint(["0"]).replace("OFFSET 0 1 0", "OFFSET 0 1 0\nCHANNELS 1 Xposition"))
    with pytest.raises(BVHError, match=r"^<string>, line 9: End Site of 'A' cannot have children"):
        parse_bvh(one_joint(["0"]).replace("OFFSET 0 1 0", "OFFSET 0 1 0\nJOINT B"))
