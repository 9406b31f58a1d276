"""Unit detection on clips whose height is known by construction.

Each clip is a root and a joint B, both with position channels, so a frame's
row says exactly where B stands: the character's extent in that frame is B's
distance from the root along one axis. The expected height, unit and scale
below are worked out by hand from the rule in ``detect_unit_scale``'s
docstring: the median extent over up to 25 evenly spaced frames, and a scale
of 1.7 m / height snapped to a known unit when within a factor of 2.
"""

from __future__ import annotations

import pytest

from workbench.motion.bvh import parse_bvh


def two_points(rows, extra_joint=False) -> str:
    """Root A and joint B (with an End Site) carrying position channels; each row
    is (A's x y z, B's x y z). ``extra_joint`` adds a joint C at A (5 points)."""
    lines = ["HIERARCHY", "ROOT A", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition",
             "JOINT B", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition",
             "End Site", "{", "OFFSET 0 0 0", "}", "}"]
    if extra_joint:
        lines += ["JOINT C", "{", "OFFSET 0 0 0", "End Site", "{", "OFFSET 0 0 0", "}", "}"]
    lines += ["}", "MOTION", f"Frames: {len(rows)}", "Frame Time: 0.04"]
    lines += [" ".join(f"{v:g}" for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def b_above(height, x=0.0, y=0.0, b_x=0.0):
    """A at (x, y, 0), B ``height`` above it (and ``b_x`` beside it)."""
    return (x, y, 0.0, b_x, height, 0.0)


def test_height_is_the_median_over_the_25_evenly_spaced_frames():
    # 49 frames: the 25 evenly spaced ones are exactly the even frames 0, 2, ..., 48.
    # Even frames: 12 of extent 1 (frame 0 among them) and 13 of extent 5 -> median 5.
    # Odd frames: extent 1; over all 49 frames the median would be 1, over frame 0 alone 1,
    # and the largest extent of the clip is 7 (an odd frame), so each shortcut shows.
    heights = []
    for frame in range(49):
        if frame % 2:
            heights.append(7.0 if frame == 1 else 1.0)
        else:
            heights.append(1.0 if frame // 2 < 12 else 5.0)
    # A stands 10 units up, so the extent is a difference of coordinates, not their sum.
    motion = parse_bvh(two_points([b_above(h, y=10.0) for h in heights]))
    assert motion.metadata["height_units"] == 5.0
    # 1.7 / 5 = 0.34 m per unit: 2.94 times the nearest unit (the meter), beyond a
    # factor of 2 (and within 3), so the estimate itself is kept.
    assert motion.metadata["unit"] == "estimated"
    assert motion.unit_scale == pytest.approx(0.34, rel=1e-12)


def test_a_height_below_one_unit_is_measured_not_replaced():
    # Extents 0.8, 0.5, 0.5: the median is 0.5 (not frame 0's 0.8).
    motion = parse_bvh(two_points([b_above(0.8), b_above(0.5), b_above(0.5)]))
    assert motion.metadata["height_units"] == 0.5
    assert motion.metadata["unit"] == "estimated"
    assert motion.unit_scale == pytest.approx(3.4, rel=1e-12)


def test_exactly_a_factor_of_two_from_a_unit_still_snaps():
    # 1.7 / 3.4 = 0.5 m per unit, exactly half a meter: "within a factor of 2".
    motion = parse_bvh(two_points([b_above(3.4)] * 4))
    assert motion.metadata["height_units"] == 3.4
    assert motion.metadata["unit"] == "m"
    assert motion.unit_scale == 1.0


def test_a_clip_collapsed_in_most_frames_measures_its_first_frame():
    # Median extent 0 (two of three frames have every point at A): the height falls
    # back to frame 0's extent, the larger of its 1.5 along X and 2 along Y (A at
    # x=5 does not count: the extent is across the points, per axis, not across a
    # point's coordinates nor across all of them). 1.7 / 2 = 0.85 m per unit snaps
    # to the meter.
    rows = [b_above(2.0, x=5.0, b_x=-1.5), b_above(0.0, x=5.0), b_above(0.0, x=5.0)]
    for extra in (False, True):
        motion = parse_bvh(two_points(rows, extra_joint=extra))
        assert motion.metadata["height_units"] == 2.0
        assert motion.metadata["unit"] == "m"
        assert motion.unit_scale == 1.0


def test_a_clip_collapsed_to_a_point_gets_a_height_of_one_unit():
    # No extent anywhere: height 1 unit, 1.7 m per unit snaps to the meter; a single
    # frame as well as several.
    for n_frames in (1, 3):
        motion = parse_bvh(two_points([b_above(0.0, x=3.0)] * n_frames, extra_joint=True))
        assert motion.metadata["height_units"] == 1.0
        assert motion.metadata["unit"] == "m"
        assert motion.unit_scale == 1.0


def test_the_25_frames_of_a_601_frame_clip_are_every_25th():
    # 601 frames: 25 evenly spaced ones are the multiples of 25 (0, 25, ..., 600), all of
    # extent 5; every other frame has extent 1. Another spacing misses them: 26 frames
    # would be the multiples of 24, of which only 0 and 600 are multiples of 25.
    heights = [5.0 if frame % 25 == 0 else 1.0 for frame in range(601)]
    motion = parse_bvh(two_points([b_above(h) for h in heights]))
    assert motion.metadata["height_units"] == 5.0
    assert motion.unit_scale == pytest.approx(0.34, rel=1e-12)


@pytest.mark.parametrize("z", [0.0, 1e7])
def test_a_collapsed_clip_far_from_the_origin_measures_its_first_frame_exactly(z):
    # As in the collapsed clip above, the height falls back to frame 0's extent: B stands
    # b beside A along X, A at X = 0. Ten million units up the Z axis (the largest value
    # a file may hold) the extent is still b to the last bit, as at the origin.
    b = 0.123456789
    rows = [(0.0, 0.0, z, b, 0.0, 0.0)] + [(0.0, 0.0, z, 0.0, 0.0, 0.0)] * 2
    text = two_points([]).replace("Frames: 0", "Frames: 3")
    text += "".join(" ".join(repr(v) for v in row) + "\n" for row in rows)
    motion = parse_bvh(text)
    assert motion.metadata["height_units"] == b
