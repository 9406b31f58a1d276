"""The body map: name tables, the topology fallback, overrides."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import real_bvh_clips
from motion.rigs import _layout, rig_bvh
from workbench.motion.bodymap import GROUP_NAMES, SEGMENT_NAMES, body_map, normalize_name
from workbench.motion.bvh import load_bvh, parse_bvh
from workbench.motion.kinematics import forward_kinematics

CLIPS = real_bvh_clips()
_MOTIONS = {}


def _load(path):
    if path not in _MOTIONS:
        _MOTIONS[path] = load_bvh(path)
    return _MOTIONS[path]


def check_consistent(skeleton, bmap):
    """Invariants every body map must satisfy."""
    parents = np.asarray(skeleton.parents)
    assert tuple(bmap.segments) == SEGMENT_NAMES
    assert set(bmap.groups) == set(GROUP_NAMES)
    for name, group in bmap.groups.items():
        assert group.points[0] == group.root or group.root in group.points, name
        assert list(group.points) == sorted(set(group.points))
        assert group.center in group.points, name
        assert set(group.segments) <= set(SEGMENT_NAMES)
        for chain in group.chains:
            assert chain[0] == group.root, name
            assert all(parents[b] == a for a, b in zip(chain, chain[1:])), name
            assert set(chain) <= set(group.points), name
    for side in ("left", "right"):
        arm = bmap.groups[f"{side}_arm"]
        assert arm.root == bmap.segments[f"{side}_upper_arm"].proximal
        assert arm.center == bmap.segments[f"{side}_forearm"].proximal
        assert bmap.segments[f"{side}_hand"].distal in arm.points
        leg = bmap.groups[f"{side}_leg"]
        assert leg.root == bmap.segments[f"{side}_thigh"].proximal
        assert leg.center == bmap.segments[f"{side}_shin"].proximal
        assert bmap.segments[f"{side}_foot"].distal in leg.points
    assert bmap.groups["full_body"].root == bmap.segments["pelvis"].proximal
    assert set(bmap.groups["both_legs"].points) >= set(bmap.groups["left_leg"].points) | set(
        bmap.groups["right_leg"].points)


def _side_of(name):
    """The side a real clip's joint name says (LeftArm, UpperArm_L, LThumb)."""
    for side, word, suffix in (("left", "Left", "_L"), ("right", "Right", "_R")):
        if name.startswith(word) or name.endswith(suffix) or (name[0] == word[0] and name[1].isupper()):
            return side
    return None


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_real_clips_map_by_name(path):
    motion = _load(path)
    bmap = body_map(motion.skeleton)
    expected = {"cmu": ("names:cmu", "names:cmu-3dsmax"), "bandai": ("names:bandai",)}[path.parent.name]
    assert bmap.how in expected
    check_consistent(motion.skeleton, bmap)
    names = motion.skeleton.names
    for segment in bmap.segments.values():
        if segment.name.startswith(("left_", "right_")):
            side = segment.name.split("_")[0]
            assert _side_of(names[segment.proximal]) == side, (segment, names[segment.proximal])
    if motion.skeleton.names.count("LeftCollar"):  # 3ds Max style: the shoulder is the upper arm
        assert names[bmap.groups["left_arm"].root] == "LeftShoulder"
    elif "LeftArm" in names:
        assert names[bmap.groups["left_arm"].root] == "LeftArm"
    # The segments have length in a standing pose, except Bandai's zero-length End Sites.
    pose = forward_kinematics(motion)[0] * motion.unit_scale
    for name in ("left_upper_arm", "left_forearm", "left_thigh", "right_shin", "abdomen", "chest"):
        segment = bmap.segments[name]
        assert np.linalg.norm(pose[segment.distal] - pose[segment.proximal]) > 0.05, name


@pytest.mark.shared_data
@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name)
def test_topology_fallback_agrees_with_the_names_on_real_clips(path):
    motion = _load(path)
    pose = forward_kinematics(motion)[0]
    by_names = body_map(motion.skeleton, pose)
    by_topology = body_map(motion.skeleton, pose, use_names=False)
    assert by_topology.how == "topology"
    check_consistent(motion.skeleton, by_topology)
    for name in GROUP_NAMES:
        if name == "head":
            continue
        assert by_topology.groups[name].root == by_names.groups[name].root, name
        assert by_topology.groups[name].points == by_names.groups[name].points, name
    for name in SEGMENT_NAMES:
        if name != "head":
            assert by_topology.segments[name] == by_names.segments[name], name


@pytest.mark.shared_data
def test_topology_fallback_over_many_poses():
    """From 10 poses of every real clip (dancing, kicking, running...), the
    topology alone finds the same limbs as the names in nearly every pose."""
    if not CLIPS:
        pytest.skip("real data not found")
    agree = total = 0
    for path in CLIPS:
        motion = _load(path)
        positions = forward_kinematics(motion)
        for frame in np.linspace(0, motion.n_frames - 1, 10).astype(int):
            by_names = body_map(motion.skeleton, positions[frame])
            try:
                alone = body_map(motion.skeleton, positions[frame], use_names=False)
            except ValueError:
                alone = None
            total += 1
            agree += alone is not None and all(
                alone.segments[k] == by_names.segments[k] for k in SEGMENT_NAMES if k != "head")
    assert agree >= 0.95 * total, f"{agree} of {total} poses"


def _expected_anchors(style):
    rows, where = _layout(style)
    return {
        "hips": where["hips"], "left_shoulder": where["Leftupper_arm"], "left_elbow": where["Leftforearm"],
        "left_wrist": where["Lefthand"], "right_hip": where["Rightthigh"], "right_knee": where["Rightshin"],
        "right_ankle": where["Rightfoot"], "head": where["head"],
    }


@pytest.mark.parametrize("style,how", [("mixamo", "names:mixamo"), ("motionbuilder", "names:cmu"),
                                       ("opaque", "topology")])
def test_synthetic_rigs(style, how):
    motion = parse_bvh(rig_bvh(style))
    bmap = body_map(motion.skeleton)
    assert bmap.how == how
    check_consistent(motion.skeleton, bmap)
    # The synthetic rigs list joints (not End Sites) in _layout order.
    joints = motion.skeleton.joint_indices
    expected = {key: int(joints[i]) for key, i in _expected_anchors(style).items()}
    assert bmap.groups["left_arm"].root == expected["left_shoulder"]
    assert bmap.groups["left_arm"].center == expected["left_elbow"]
    assert bmap.segments["left_forearm"].distal == expected["left_wrist"]
    assert bmap.groups["right_leg"].center == expected["right_knee"]
    assert bmap.segments["right_shin"].distal == expected["right_ankle"]
    assert bmap.groups["head"].center == expected["head"]
    # Topology alone, from the T-pose and from a moving frame, gives the same map.
    for pose in (None, forward_kinematics(motion)[7]):
        alone = body_map(motion.skeleton, pose, use_names=False)
        assert alone.segments == bmap.segments
        assert {k: (g.root, g.points) for k, g in alone.groups.items()} == {
            k: (g.root, g.points) for k, g in bmap.groups.items()}


def test_topology_left_right_follows_the_facing_direction():
    motion = parse_bvh(rig_bvh("opaque"))
    pose = forward_kinematics(motion)[0]
    facing_back = pose * np.array([-1.0, 1.0, -1.0])  # turned 180 degrees about Y
    a = body_map(motion.skeleton, pose)
    b = body_map(motion.skeleton, facing_back)
    assert a.segments == b.segments
    mirrored = pose * np.array([-1.0, 1.0, 1.0])  # a mirror image swaps the sides
    c = body_map(motion.skeleton, mirrored)
    assert c.segments["left_upper_arm"] == a.segments["right_upper_arm"].__class__(
        "left_upper_arm", a.segments["right_upper_arm"].proximal, a.segments["right_upper_arm"].distal)


def test_overrides():
    motion = parse_bvh(rig_bvh("mixamo"))
    sk = motion.skeleton
    bmap = body_map(sk, overrides={
        "left_shoulder": "mixamorig:LeftShoulder",
        "right_hand": ("mixamorig:RightHand", "mixamorig:RightHandMiddle3"),
        "head": {"center": "mixamorig:Neck"},
        "right_arm": {"root": sk.index("mixamorig:RightShoulder")},
    })
    assert bmap.how == "names:mixamo+overrides"
    assert bmap.groups["left_arm"].root == sk.index("mixamorig:LeftShoulder")
    assert bmap.segments["left_upper_arm"].proximal == sk.index("mixamorig:LeftShoulder")
    assert bmap.segments["right_hand"].distal == sk.index("mixamorig:RightHandMiddle3")
    assert bmap.groups["head"].center == sk.index("mixamorig:Neck")
    right = bmap.groups["right_arm"]
    assert right.root == sk.index("mixamorig:RightShoulder") and right.points[0] == right.root
    with pytest.raises(ValueError, match="unknown body-map override .left_wing."):
        body_map(sk, overrides={"left_wing": "x"})
    with pytest.raises(ValueError, match="no joint named 'Nope'"):
        body_map(sk, overrides={"left_elbow": "Nope"})
    with pytest.raises(ValueError, match="only 'root' and 'center'"):
        body_map(sk, overrides={"head": {"points": [1]}})
    with pytest.raises(ValueError, match="is not an ancestor"):
        body_map(sk, overrides={"left_elbow": "mixamorig:RightForeArm"})


def test_bad_reference_shape_and_unmappable_rig():
    motion = parse_bvh(rig_bvh("opaque"))
    with pytest.raises(ValueError, match="rest_positions must have shape"):
        body_map(motion.skeleton, np.zeros((3, 3)))
    chain = parse_bvh("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n End Site\n {\n"
                      "  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0\n")
    with pytest.raises(ValueError, match="never branches"):
        body_map(chain.skeleton)
