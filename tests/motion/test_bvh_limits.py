"""Hostile BVH files: huge or deep hierarchies, lying frame counts, overflowing
numbers. Each is refused with an error naming the file and line, quickly, or
read correctly without recursion."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest

from motion.rigs import rig_bvh
from workbench.motion import bvh
from workbench.motion.bvh import BVHError, format_bvh, load_bvh, parse_bvh
from workbench.motion.kinematics import forward_kinematics


def chain(depth: int, n_frames: int = 2, offset: str = "0 1 0") -> str:
    """A root with a chain of ``depth`` joints, each one unit above its parent."""
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition"]
    for index in range(1, depth):
        lines += [f"JOINT j{index}", "{", f"OFFSET {offset}", "CHANNELS 1 Zrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * depth
    lines += ["MOTION", f"Frames: {n_frames}", "Frame Time: 0.033333"]
    lines += [" ".join(["0"] * (3 + depth - 1))] * n_frames
    return "\n".join(lines) + "\n"


def flat(n_joints: int) -> str:
    """A root with ``n_joints`` children, each with an End Site (End Site naming)."""
    lines = ["HIERARCHY", "ROOT root", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition"]
    for index in range(n_joints):
        lines += [f"JOINT j{index}", "{", "OFFSET 1 0 0", "End Site", "{", "OFFSET 0 1 0", "}", "}"]
    lines += ["}", "MOTION", "Frames: 1", "Frame Time: 0.03", "0 0 0"]
    return "\n".join(lines) + "\n"


def test_a_chain_as_deep_as_the_limit_parses_and_moves_without_recursion():
    depth = bvh.MAX_POINTS - 1  # joints plus the End Site
    started = time.perf_counter()
    motion = parse_bvh(chain(depth), unit_scale=0.01)
    positions = forward_kinematics(motion)
    assert positions.shape == (2, depth + 1, 3)
    np.testing.assert_allclose(positions[0, -1], [0, depth, 0])
    again = parse_bvh(format_bvh(motion), unit_scale=0.01)  # the writer does not recurse either
    assert again.skeleton.names == motion.skeleton.names
    assert time.perf_counter() - started < 10.0


def test_10000_deep_and_20000_wide_hierarchies_are_refused_at_the_limit_fast():
    for text in (chain(10_000), flat(20_000)):
        started = time.perf_counter()
        with pytest.raises(BVHError, match=rf"more than {bvh.MAX_POINTS} joints"):
            parse_bvh(text, source="big.bvh")
        assert time.perf_counter() - started < 1.0


def test_end_site_naming_is_linear_and_unique():
    motion = parse_bvh(flat(bvh.MAX_POINTS // 2 - 1), unit_scale=0.01)
    names = motion.skeleton.names
    assert len(set(names)) == len(names) and "j7_end" in names


def test_frames_zero_is_an_error_not_an_index_error():
    text = rig_bvh("motionbuilder", n_frames=1)
    head = text[:text.index("Frames:")]
    with pytest.raises(BVHError, match=r"line \d+: 'Frames: 0'"):
        parse_bvh(head + "Frames: 0\nFrame Time: 0.033333\n", source="zero.bvh")


def test_declared_frames_are_checked_against_the_file_size_before_allocating():
    text = rig_bvh("motionbuilder", n_frames=2).replace("Frames: 2", "Frames: 999999999999")
    started = time.perf_counter()
    with pytest.raises(BVHError, match="frame-points|truncated"):
        parse_bvh(text, source="liar.bvh")
    text = rig_bvh("motionbuilder", n_frames=2).replace("Frames: 2", "Frames: 20000")
    with pytest.raises(BVHError, match=r"line \d+: 'Frames: 20000' of \d+ channels needs"):
        parse_bvh(text, source="liar.bvh")
    assert time.perf_counter() - started < 1.0


def test_overflowing_offsets_and_values_are_refused():
    with pytest.raises(BVHError, match=r"line \d+: OFFSET of 'j1' is 1e\+308, beyond"):
        parse_bvh(chain(3, offset="0 1e308 0"), source="inf.bvh")
    text = chain(3).rstrip("\n").rsplit("\n", 1)[0] + "\n1e308 0 0 0 0\n"
    with pytest.raises(BVHError, match=r"line \d+: value 1 .*not a finite number within"):
        parse_bvh(text, source="inf.bvh")


def test_channel_counts_and_names_are_bounded():
    text = chain(2).replace("CHANNELS 1 Zrotation", "CHANNELS 999999999 Zrotation")
    with pytest.raises(BVHError, match=r"number of channels \(0 to 6\)"):
        parse_bvh(text)
    text = chain(2).replace("JOINT j1", "JOINT " + "n" * 100_000)
    with pytest.raises(BVHError) as caught:
        parse_bvh(text)
    assert "longer than" in str(caught.value) and len(str(caught.value)) < 300


def test_a_runaway_hierarchy_is_refused():
    text = chain(2).replace("OFFSET 0 1 0", "OFFSET 0 1 0 " + "OFFSET 0 1 0 " * 20_000, 1)
    with pytest.raises(BVHError, match="HIERARCHY section is longer"):
        parse_bvh(text)


def test_a_huge_frame_line_is_not_split_into_memory():
    # A line of 300 000 two-digit values (0.9 MB of text): split into a list it would
    # take some 18 MB (300 000 small strings); the reader holds the line and at most one
    # more copy of it (measured: 1.8 MB).
    text = chain(2, n_frames=1).rstrip("\n").rsplit("\n", 1)[0] + "\n" + "10 " * 300_000 + "\n"
    tracemalloc.start()
    try:
        with pytest.raises(BVHError, match=r"frame has 300000 values, the hierarchy declares 4"):
            parse_bvh(text)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * len(text), f"{peak / 1e6:.1f} MB for a {len(text) / 1e6:.1f} MB line"


def test_special_and_oversized_files(tmp_path):
    with pytest.raises(BVHError, match="not a regular file"):
        load_bvh("/dev/zero")
    big = tmp_path / "big.bvh"
    with big.open("wb") as stream:
        stream.truncate(bvh.MAX_FILE_BYTES + 1)
    with pytest.raises(BVHError, match="at most"):
        load_bvh(big)


def test_save_bvh_is_atomic_and_refuses_special_targets(tmp_path):
    motion = parse_bvh(chain(3), unit_scale=0.01)
    with pytest.raises(ValueError, match="not a regular file"):
        bvh.save_bvh(motion, "/dev/null")
    target = tmp_path / "out.bvh"
    target.write_text("previous")
    bvh.save_bvh(motion, target)
    assert load_bvh(target, unit_scale=0.01).skeleton.names == motion.skeleton.names
    assert [p.name for p in tmp_path.iterdir()] == ["out.bvh"]
