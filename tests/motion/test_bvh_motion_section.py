"""The MOTION section of a BVH file, line by line: its two headers, the sizes it
declares against the limits, and the frame lines. Every file is written by hand
(the line numbers below are counted off the text), and every expected value or
error is read off it."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.motion import bvh
from workbench.motion.bvh import BVHError, parse_bvh

# Lines 1-10 the hierarchy (one root with 3 channels and an End Site, 2 points),
# 11 MOTION, 12 Frames, 13 Frame Time, 14 on the frames.
HIERARCHY = ("HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zrotation\n"
             "End Site\n{\nOFFSET 0 1 0\n}\n}\n")


def clip(rows=("1 2 3", "4 5 6"), frames=None, frame_time="0.5", head=HIERARCHY) -> str:
    count = len(rows) if frames is None else frames
    return (head + f"MOTION\nFrames: {count}\nFrame Time: {frame_time}\n"
            + "".join(row + "\n" for row in rows))


def test_a_clip_reads_to_the_values_frame_time_and_source_of_its_text():
    motion = parse_bvh(clip(), source="walk.bvh", unit_scale=2)
    np.testing.assert_array_equal(motion.values, [[1, 2, 3], [4, 5, 6]])
    assert motion.values.dtype == np.float64
    assert motion.frame_time == 0.5 and motion.source == "walk.bvh"
    assert motion.unit_scale == 2.0 and type(motion.unit_scale) is float
    assert motion.metadata == {}


def test_the_detected_unit_is_written_into_the_metadata():
    # A and its End Site one unit apart along Y in both frames (the root's turn about
    # Z and its travel keep the extent at 1 only at 0 degrees, so turn by 0 here):
    # height 1 unit, 1.7 m per unit snaps to the meter.
    motion = parse_bvh(clip(rows=("5 0 0", "6 0 0")))
    assert motion.metadata == {"unit": "m", "height_units": 1.0}
    assert motion.unit_scale == 1.0 and motion.source == "<string>"


def test_a_text_longer_than_the_limit_is_refused_before_it_is_read(monkeypatch):
    text = clip()
    monkeypatch.setattr(bvh, "MAX_FILE_BYTES", len(text))
    assert parse_bvh(text, unit_scale=1.0).n_frames == 2
    with pytest.raises(BVHError, match=rf"^big\.bvh: longer than {len(text)} characters \(the "
                                       r"limit for a BVH file\)$"):
        parse_bvh(text + " ", source="big.bvh", unit_scale=1.0)


def test_a_hierarchy_without_motion_names_its_last_line():
    with pytest.raises(BVHError, match=r"^clip\.bvh, line 10: no MOTION section$"):
        parse_bvh(HIERARCHY, source="clip.bvh")
    with pytest.raises(BVHError, match=r"^clip\.bvh, line 12: no MOTION section$"):
        parse_bvh(HIERARCHY + "\n\n", source="clip.bvh")


def test_a_one_line_hierarchy_without_motion_names_line_one():
    with pytest.raises(BVHError, match=r"^c, line 1: no MOTION section$"):
        parse_bvh("HIERARCHY ROOT A { CHANNELS 1 Xposition }", source="c")


def test_a_hierarchy_without_channels_has_no_motion():
    head = HIERARCHY.replace("CHANNELS 3 Xposition Yposition Zrotation\n", "")
    # MOTION on line 10 now.
    with pytest.raises(BVHError, match=r"^clip\.bvh, line 10: the hierarchy declares no channels, "
                                       r"so there is no motion$"):
        parse_bvh(clip(head=head), source="clip.bvh")


@pytest.mark.parametrize("tail", ["", "\n\n", "Frames: 1\n", "\nFrames: 1\n\n"])
def test_missing_headers_name_the_motion_line(tail):
    with pytest.raises(BVHError, match=r"^clip\.bvh, line 11: MOTION section lacks 'Frames:' and "
                                       r"'Frame Time:'$"):
        parse_bvh(HIERARCHY + "MOTION\n" + tail, source="clip.bvh")


def test_headers_after_blank_lines_are_read_and_their_errors_name_their_own_lines():
    # MOTION on 11, blank 12, Frames on 13, blank 14 and 15, Frame Time on 16.
    spaced = HIERARCHY + "MOTION\n\nFrames: 1\n\n  \nFrame Time: 0.25\n\n7 8 9\n"
    motion = parse_bvh(spaced, unit_scale=1.0)
    np.testing.assert_array_equal(motion.values, [[7, 8, 9]])
    assert motion.frame_time == 0.25
    with pytest.raises(BVHError, match=r"^c, line 13: expected 'Frames:', found 'Frame: 1'$"):
        parse_bvh(spaced.replace("Frames:", "Frame:"), source="c")
    with pytest.raises(BVHError, match=r"^c, line 16: expected 'Frame Time:', found "
                                       r"'FrameTime: 0.25'$"):
        parse_bvh(spaced.replace("Frame Time:", "FrameTime:"), source="c")
    with pytest.raises(BVHError, match=r"^c, line 16: 'Frame Time:' needs a number, found 'fast'$"):
        parse_bvh(spaced.replace("0.25", "fast"), source="c")
    with pytest.raises(BVHError, match=r"^c, line 13: 'Frames:' needs a whole number, found '1.0'$"):
        parse_bvh(spaced.replace("Frames: 1", "Frames: 1.0"), source="c")


def test_header_keys_ignore_case_and_spacing():
    text = clip().replace("Frames:", "FRAMES :").replace("Frame Time:", "frame   time:")
    np.testing.assert_array_equal(parse_bvh(text, unit_scale=1.0).values, [[1, 2, 3], [4, 5, 6]])


@pytest.mark.parametrize("count", ["-1", "+1", "", "1e3", "0x2", "9" * 13])
def test_a_frame_count_that_is_not_a_short_whole_number_is_refused(count):
    # Thirteen nines are one digit more than a count may have.
    with pytest.raises(BVHError, match=r"^c, line 12: 'Frames:' needs a whole number, found "
                                       rf"'{count}'$".replace("+", r"\+")):
        parse_bvh(clip(frames=count), source="c")


def test_twelve_digits_are_a_count_checked_against_the_limit():
    with pytest.raises(BVHError, match=r"^c, line 12: 999999999999 frames of 2 points exceed the "
                                       rf"limit of {bvh.MAX_FRAME_POINTS} frame-points "
                                       r"\(frames x joints\)$"):
        parse_bvh(clip(frames="999999999999"), source="c")


def test_zero_frames_is_refused():
    with pytest.raises(BVHError, match=r"^c, line 12: 'Frames: 0': a clip needs at least one "
                                       r"frame$"):
        parse_bvh(clip(rows=(), frames="0"), source="c")


@pytest.mark.parametrize("frame_time", ["1e-05", "10", "10.0"])
def test_frame_times_at_the_ends_of_the_range_are_read(frame_time):
    assert parse_bvh(clip(frame_time=frame_time), unit_scale=1.0).frame_time == float(frame_time)


@pytest.mark.parametrize("frame_time", ["9.99e-06", "10.001", "0", "-0.5", "inf", "nan", "-inf"])
def test_frame_times_outside_the_range_are_refused(frame_time):
    with pytest.raises(BVHError, match=r"^c, line 13: 'Frame Time:' must be between 1e-05 and 10 "
                                       rf"s, found '{frame_time}'$"):
        parse_bvh(clip(frame_time=frame_time), source="c")


def test_frames_times_points_at_the_limit_are_read_and_one_more_is_refused(monkeypatch):
    # 2 frames of 2 points: 4 frame-points.
    monkeypatch.setattr(bvh, "MAX_FRAME_POINTS", 4)
    assert parse_bvh(clip(), unit_scale=1.0).n_frames == 2
    monkeypatch.setattr(bvh, "MAX_FRAME_POINTS", 3)
    with pytest.raises(BVHError, match=r"^c, line 12: 2 frames of 2 points exceed the limit of 3 "
                                       r"frame-points \(frames x joints\)$"):
        parse_bvh(clip(), source="c", unit_scale=1.0)


def test_a_declared_count_the_text_cannot_hold_names_both_sizes():
    # 3 frames of 3 channels need at least 3 x 2 x 3 = 18 characters; "1 2 3\n4 5 6\n" is 12.
    with pytest.raises(BVHError, match=r"^c, line 12: 'Frames: 3' of 3 channels needs at least 18 "
                                       r"characters, the file has 12 after 'Frame Time:': the "
                                       r"motion is truncated$"):
        parse_bvh(clip(frames=3), source="c")
    # 17 characters after the frame time (one short of 18, the last line's end) are
    # enough to be looked at: the third line is then missing, not the size.
    rows = ("1 2 3", "4 5 6", "7 8")
    with pytest.raises(BVHError, match=r"^c, line 16: frame has 2 values, the hierarchy declares "
                                       r"3 channels$"):
        parse_bvh(clip(rows=rows, frames=3).rstrip("\n") + "  ", source="c")
    # 16 characters are refused by their size.
    with pytest.raises(BVHError, match=r"^c, line 12: 'Frames: 3' of 3 channels needs at least 18 "
                                       r"characters, the file has 16 after"):
        parse_bvh(clip(rows=rows, frames=3).rstrip("\n") + " ", source="c")


def test_a_missing_frame_line_says_how_many_were_found():
    # Enough characters for 3 frames, but blank lines instead of the third frame.
    text = clip(frames=3) + " " * 10 + "\n\n"
    with pytest.raises(BVHError, match=r"^c, line 17: motion is truncated: 'Frames: 3' but only 2 "
                                       r"frame lines$"):
        parse_bvh(text, source="c")


@pytest.mark.parametrize("row,found", [("1 2", 2), ("1 2 3 4", 4), ("1 2 3 4 5 6 7", 7)])
def test_a_frame_with_the_wrong_number_of_values_says_how_many(row, found):
    with pytest.raises(BVHError, match=rf"^c, line 15: frame has {found} values, the hierarchy "
                                       r"declares 3 channels$"):
        parse_bvh(clip(rows=("1 2 3", row + "    ")), source="c")  # spaces: not too short


def test_frame_lines_may_have_blank_lines_and_any_whitespace_between_them():
    text = clip(rows=("\t1  2\t3  ", "", "   ", "4 5 6"), frames=2)
    np.testing.assert_array_equal(parse_bvh(text, unit_scale=1.0).values, [[1, 2, 3], [4, 5, 6]])


def test_a_frame_line_beyond_the_count_names_its_line():
    with pytest.raises(BVHError, match=r"^c, line 17: more frame lines than 'Frames: 2' "
                                       r"announces$"):
        parse_bvh(clip(rows=("1 2 3", "4 5 6", "", "7 8 9")).replace("Frames: 4", "Frames: 2"),
                  source="c")
    # Blank lines and spaces after the last frame are not frames.
    motion = parse_bvh(clip() + "\n  \n\t\n", unit_scale=1.0)
    assert motion.n_frames == 2
