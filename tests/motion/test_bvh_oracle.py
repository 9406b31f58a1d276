"""BVH files checked by an independent reader and writer: bvhio (PyPI), which
parses the hierarchy, channels and frames itself, turns each frame's channels
into a position and a quaternion per joint, and poses the joints with its own
maths (PyGLM, single precision).

The rigs' points are in any parents-first order, not only the depth-first
order a file lists them in.

Random rigs (topology, bone lengths, channel orders and subsets, position
channels on some joints), frame counts and frame rates: what the workbench
writes, bvhio must read back to the same joints at the same places; what bvhio
writes, the workbench must read to the same places.
"""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from workbench.motion.bvh import format_bvh, load_bvh, motion_with_positions, save_bvh
from workbench.motion.kinematics import forward_kinematics

from .randomrigs import frame_counts, frame_times, joint_counts, random_motion, seeds

with warnings.catch_warnings():
    # bvhio imports PyGLM by the name PyGLM says it will retire.
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    import bvhio


# bvhio poses in float32: about 1e-7 relative, a few 1e-5 units on these rigs.
ATOL = 2e-3


def bvhio_joint_positions(path, n_frames):
    """{joint name: (F, 3) world positions} as bvhio poses them."""
    root = bvhio.readAsHierarchy(str(path))
    out = {}
    for frame in range(n_frames):
        root.loadPose(frame)
        for joint, _, _ in root.layout():
            out.setdefault(joint.Name, []).append(np.array(joint.PositionWorld, dtype=np.float64))
    return {name: np.array(rows) for name, rows in out.items()}


def depth_first(skeleton):
    """Joint indices (no End Sites) in the order a BVH file lists them."""
    order = []

    def visit(j):
        order.append(j)
        for child in np.flatnonzero(skeleton.parents == j):
            if not skeleton.is_end_site[child]:
                visit(int(child))

    visit(int(np.flatnonzero(skeleton.parents < 0)[0]))
    return order


@given(seed=seeds, n_joints=joint_counts, n_frames=frame_counts, frame_time=frame_times)
def test_written_bvh_reads_back_in_bvhio(tmp_path_factory, seed, n_joints, n_frames, frame_time):
    rng = np.random.default_rng(seed)
    motion = random_motion(rng, n_joints, n_frames, frame_time, every_joint_rotates=True)
    path = save_bvh(motion, tmp_path_factory.mktemp("bvh") / "clip.bvh")
    skeleton = motion.skeleton
    fk = forward_kinematics(motion)

    container = bvhio.readAsBvh(str(path))
    assert container.FrameCount == n_frames
    assert container.FrameTime == np.float64(f"{frame_time:.10g}")
    joints = [j for j, _, _ in container.Root.layout()]
    expected = depth_first(skeleton)
    assert [j.Name for j in joints] == [skeleton.names[k] for k in expected]
    for joint, k in zip(joints, expected):
        assert list(joint.Channels) == list(skeleton.channels[k])
        np.testing.assert_allclose(np.array(joint.Offset), skeleton.offsets[k], rtol=1e-6, atol=1e-5)
        ends = [c for c in np.flatnonzero(skeleton.parents == k) if skeleton.is_end_site[c]]
        if ends:
            np.testing.assert_allclose(np.array(joint.EndSite), skeleton.offsets[ends[0]],
                                       rtol=1e-6, atol=1e-5)

    placed = bvhio_joint_positions(path, n_frames)
    assert set(placed) == {skeleton.names[k] for k in expected}
    for name, world in placed.items():
        np.testing.assert_allclose(world, fk[:, skeleton.index(name)], rtol=1e-5, atol=ATOL)


@given(seed=seeds, n_joints=st.integers(2, 10), n_frames=frame_counts, frame_time=frame_times)
def test_exported_positions_are_where_bvhio_puts_the_joints(tmp_path_factory, seed, n_joints,
                                                            n_frames, frame_time):
    # Any new positions (stretched, moved): the export must reproduce them for every
    # joint and every End Site it turned into a joint.
    rng = np.random.default_rng(seed)
    motion = random_motion(rng, n_joints, n_frames, frame_time, every_joint_rotates=True)
    target = forward_kinematics(motion) + rng.normal(0, 3, (n_frames, motion.skeleton.n_points, 3))
    exported = motion_with_positions(motion, target)
    path = save_bvh(exported, tmp_path_factory.mktemp("bvh") / "exaggerated.bvh")
    posed = bvhio_joint_positions(path, n_frames)
    for j, name in enumerate(motion.skeleton.names):
        np.testing.assert_allclose(posed[name], target[:, j], rtol=1e-5, atol=ATOL)


@given(seed=seeds, n_joints=joint_counts, n_frames=frame_counts, frame_time=frame_times)
def test_bvh_written_by_bvhio_loads_to_the_same_pose(tmp_path_factory, seed, n_joints, n_frames,
                                                     frame_time):
    rng = np.random.default_rng(seed)
    motion = random_motion(rng, n_joints, n_frames, frame_time, every_joint_rotates=True)
    folder = tmp_path_factory.mktemp("bvh")
    ours = save_bvh(motion, folder / "ours.bvh")
    theirs = folder / "theirs.bvh"
    bvhio.writeBvh(str(theirs), bvhio.readAsBvh(str(ours)), percision=9)
    reloaded = load_bvh(theirs, unit_scale=1.0)
    assert reloaded.n_frames == n_frames
    assert reloaded.frame_time == np.float64(f"{frame_time:.10g}")
    fk = forward_kinematics(reloaded)
    posed = bvhio_joint_positions(theirs, n_frames)
    for name, world in posed.items():
        np.testing.assert_allclose(fk[:, reloaded.skeleton.index(name)], world, rtol=1e-5,
                                   atol=ATOL)


def test_written_text_is_the_documented_layout():
    rng = np.random.default_rng(0)
    motion = random_motion(rng, 2, 2, 1 / 30, every_joint_rotates=True)
    lines = format_bvh(motion).splitlines()
    assert lines[0] == "HIERARCHY" and lines[1] == "ROOT j0" and lines[2] == "{"
    assert lines[3].startswith("\tOFFSET ") and lines[4].startswith("\tCHANNELS ")
    motion_at = lines.index("MOTION")
    assert lines[motion_at + 1] == "Frames: 2"
    assert lines[motion_at + 2] == "Frame Time: 0.03333333333"
    assert len(lines) == motion_at + 5
    row = [float(v) for v in lines[motion_at + 3].split()]
    np.testing.assert_allclose(row, motion.values[0], rtol=1e-11)
