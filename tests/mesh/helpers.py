"""A small synthetic humanoid, its body map and a stand-in exaggeration result.

The synthetic rig (T-pose, centimetres, Y up, facing +z, left at +x) is built
here so the mesh tests do not depend on the motion stage's body-map search; the
real ``body_map`` and ``exaggerate`` are used for the real clips when present.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.motion.bodymap import BodyMap, LimbGroup, Segment
from workbench.motion.kinematics import forward_kinematics_values, rest_positions
from workbench.motion.skeleton import Skeleton

ROT = ("Zrotation", "Xrotation", "Yrotation")
POINTS = [
    # name, parent, offset
    ("Hips", None, (0, 95, 0)),
    ("Spine", "Hips", (0, 10, 0)),
    ("Chest", "Spine", (0, 15, 0)),
    ("Neck", "Chest", (0, 20, 0)),
    ("Head", "Neck", (0, 8, 0)),
    ("Head_end", "Head", (0, 18, 0)),
]
for side, sign in (("Left", 1), ("Right", -1)):
    POINTS += [
        (f"{side}Shoulder", "Chest", (sign * 5, 17, 0)),
        (f"{side}Arm", f"{side}Shoulder", (sign * 12, 0, 0)),
        (f"{side}ForeArm", f"{side}Arm", (sign * 28, 0, 0)),
        (f"{side}Hand", f"{side}ForeArm", (sign * 25, 0, 0)),
        (f"{side}Hand_end", f"{side}Hand", (sign * 12, 0, 0)),
        (f"{side}UpLeg", "Hips", (sign * 9, -5, 0)),
        (f"{side}Leg", f"{side}UpLeg", (0, -42, 0)),
        (f"{side}Foot", f"{side}Leg", (0, -40, 0)),
        (f"{side}Toe", f"{side}Foot", (0, -6, 14)),
        (f"{side}Toe_end", f"{side}Toe", (0, 0, 5)),
    ]


def make_skeleton() -> Skeleton:
    names = tuple(p[0] for p in POINTS)
    parents = np.array([-1 if p[1] is None else names.index(p[1]) for p in POINTS])
    end = np.array([n.endswith("_end") for n in names])
    channels = tuple(() if e else (("Xposition", "Yposition", "Zposition") + ROT if i == 0 else ROT)
                     for i, e in enumerate(end))
    return Skeleton(names=names, parents=parents,
                    offsets=np.array([p[2] for p in POINTS], dtype=float),
                    channels=channels, is_end_site=end)


SEGMENTS = {
    "pelvis": ("Hips", "Spine"), "abdomen": ("Spine", "Chest"), "chest": ("Chest", "Neck"),
    "head": ("Neck", "Head_end"),
}
for _side, _s in (("Left", "left"), ("Right", "right")):
    SEGMENTS.update({
        f"{_s}_upper_arm": (f"{_side}Arm", f"{_side}ForeArm"),
        f"{_s}_forearm": (f"{_side}ForeArm", f"{_side}Hand"),
        f"{_s}_hand": (f"{_side}Hand", f"{_side}Hand_end"),
        f"{_s}_thigh": (f"{_side}UpLeg", f"{_side}Leg"),
        f"{_s}_shin": (f"{_side}Leg", f"{_side}Foot"),
        f"{_s}_foot": (f"{_side}Foot", f"{_side}Toe_end"),
    })


def _subtree(skeleton, root: int) -> tuple:
    out, parents = [root], np.asarray(skeleton.parents)
    for i in range(len(parents)):
        if parents[i] in out and i not in out:
            out.append(i)
    return tuple(out)


def make_body_map(skeleton, segments=SEGMENTS, groups=None) -> BodyMap:
    """A BodyMap by joint names: ``segments`` name -> (proximal name, distal name),
    ``groups`` name -> (root name, center name, segment names)."""
    idx = skeleton.index
    segs = {n: Segment(n, idx(a), idx(b)) for n, (a, b) in segments.items()}
    sides = {"left_arm": "left", "right_arm": "right", "left_leg": "left", "right_leg": "right"}
    if groups is None:
        groups = {}
        for g, s in sides.items():
            parts = (f"{s}_upper_arm", f"{s}_forearm", f"{s}_hand") if g.endswith("arm") else (
                f"{s}_thigh", f"{s}_shin", f"{s}_foot")
            groups[g] = (parts[0], parts[1], parts)
        groups["both_legs"] = ("pelvis", "pelvis", tuple(groups["left_leg"][2] + groups["right_leg"][2]))
        groups["upper_body"] = ("abdomen", "chest", ("abdomen", "chest", "head") + groups["left_arm"][2]
                                + groups["right_arm"][2])
        groups["head"] = ("head", "head", ("head",))
        groups["full_body"] = ("pelvis", "chest", tuple(segments))
    out = {}
    for g, (root_seg, center_seg, parts) in groups.items():
        root = segs[root_seg].proximal
        points = _subtree(skeleton, root)
        parents = np.asarray(skeleton.parents)
        ends = [p for p in points if not np.any(parents == p)]
        chains = []
        for e in ends:
            chain, p = [], e
            while p != -1 and p in points:
                chain.append(p)
                if p == root:
                    break
                p = parents[p]
            chains.append(tuple(reversed(chain)))
        out[g] = LimbGroup(g, root, segs[center_seg].distal, points, tuple(parts), tuple(chains))
    return BodyMap(segments=segs, groups=out, how="names:test")


def make_motion_positions(skeleton, n_frames=90, seed=0) -> np.ndarray:
    """(F, J, 3): the rig walking forward while turning, arms and legs swinging."""
    rng = np.random.default_rng(seed)
    n_channels = sum(len(c) for c in skeleton.channels)
    t = np.linspace(0, 3, n_frames)[:, None]
    phase = rng.uniform(0, 2 * np.pi, n_channels)[None]
    amp = rng.uniform(5, 35, n_channels)[None]
    values = amp * np.sin(2 * np.pi * 0.7 * t + phase)
    values[:, 0:3] = np.concatenate([20 * t, 95 + 2 * np.sin(4 * t), 10 * t], axis=1)
    values[:, 3:5] *= 0.2  # the root sways a little about Z and X
    values[:, 5] = 60 * t[:, 0]  # and turns about Y (root channels: position, Z, X, Y)
    return forward_kinematics_values(skeleton, values)


@dataclass
class Order:
    group: str
    magnitude: float
    start: float = 0.0
    duration: float = 1.0
    smooth: bool = False


@dataclass
class FakeResult:
    """Stand-in for ExaggerationResult: the fields the mesh stage reads."""

    original: np.ndarray
    positions: np.ndarray
    frame_time: float
    order: Order
    window: tuple
    fade: np.ndarray
    fallbacks: list = field(default_factory=list)


def stretch_result(original, frame_time, body_map, group="left_arm", magnitude=3.0,
                   window=(20, 70), amount=0.5) -> FakeResult:
    """Stretch a group's points about its root by 1 + amount * fade (fade a smooth bump)."""
    original = np.asarray(original, dtype=float)
    n = len(original)
    first, stop = window
    fade = np.zeros(n)
    s = (np.arange(first, stop) - first) / max(stop - first - 1, 1)
    fade[first:stop] = np.sin(np.pi * s) ** 2
    g = body_map.groups[group]
    pts = np.array([p for p in g.points if p != g.root])
    out = original.copy()
    root = original[:, g.root][:, None]
    out[:, pts] = root + (original[:, pts] - root) * (1 + amount * fade)[:, None, None]
    order = Order(group, magnitude, first * frame_time, (stop - first) * frame_time)
    return FakeResult(original, out, frame_time, order, (first, stop), fade)


def synthetic_case(group="left_arm", magnitude=3.0, n_frames=90):
    """skeleton, body_map, rest (J, 3), result for the synthetic rig."""
    skel = make_skeleton()
    bmap = make_body_map(skel)
    rest = rest_positions(skel)
    original = make_motion_positions(skel, n_frames)
    result = stretch_result(original, 1 / 30, bmap, group, magnitude,
                            window=(n_frames // 5, n_frames * 4 // 5))
    return skel, bmap, rest, result


def real_result(positions, frame_time, body_map, group, magnitude=3.0):
    """The paper's exaggeration of ``group`` over the middle half of the clip."""
    from workbench.exaggeration.velocity import ExaggerationOrder, exaggerate

    n = len(positions)
    order = ExaggerationOrder(group=group, magnitude=magnitude, start=n * frame_time / 4,
                              duration=n * frame_time / 2)
    return exaggerate(positions, frame_time, body_map, order)
