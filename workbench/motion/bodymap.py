"""The body map: joints -> the paper's 16 body parts and the limb groups a gesture can select.

A ``Segment`` runs from a proximal to a distal point (indices into the
positions array of shape (F, J, 3) from forward kinematics). A ``LimbGroup``
lists its points from its root joint outwards in hierarchical order, and its
segments from the root limb outwards (the order of the mesh scale
MS_i = magnitude + i * F of the paper's equation 8).
"""

from __future__ import annotations

from dataclasses import dataclass

SEGMENT_NAMES = (
    "pelvis", "abdomen", "chest", "head",
    "left_upper_arm", "left_forearm", "left_hand",
    "right_upper_arm", "right_forearm", "right_hand",
    "left_thigh", "left_shin", "left_foot",
    "right_thigh", "right_shin", "right_foot",
)

GROUP_NAMES = (
    "left_arm", "right_arm", "left_leg", "right_leg",
    "both_legs", "upper_body", "head", "full_body",
)
#: the group an order or a new gesture gets until the user picks one (a right-handed swipe)
DEFAULT_GROUP = "right_arm"


@dataclass(frozen=True)
class Segment:
    """One of the 16 body parts: a limb mesh spans proximal -> distal."""

    name: str
    proximal: int
    distal: int


@dataclass(frozen=True)
class LimbGroup:
    """What a gesture selects.

    root : int       the joint the group's motion is taken relative to
    center : int     the center-of-view joint for the camera (elbow for an arm)
    points : tuple   the group's points, root first, parents before children
    segments : tuple segment names, the root limb first
    chains : tuple   tuple of point-index tuples, each a chain root -> end
    """

    name: str
    root: int
    center: int
    points: tuple
    segments: tuple
    chains: tuple


@dataclass(frozen=True)
class BodyMap:
    """segments: name -> Segment (all 16); groups: name -> LimbGroup (all 8);
    how: "names:<rig>" or "topology", saying how the map was found."""

    segments: dict
    groups: dict
    how: str = ""


# ---------------------------------------------------------------------------
# Finding the body map of a skeleton
# ---------------------------------------------------------------------------
#
# The map is built from a few anchor joints (hips, head, and for each side the
# shoulder, elbow, wrist, hip, knee, ankle and toe joints). Name tables give the
# anchors of known rigs; for any other rig they are found from the topology and
# the rest pose. Everything else (spine, chest, neck, the end points of the hand,
# foot and head, the chains) follows from the anchors and the hierarchy, so a
# name table only has to name the joints a person would recognize.
#
# Nothing here is a library's job: motion libraries (fairmotion, bvhtoolbox)
# stop at the hierarchy and leave the semantic labelling to the user.

import numpy as np  # noqa: E402

SIDE_ANCHORS = ("shoulder", "elbow", "wrist", "hip", "knee", "ankle", "toe")
ANCHOR_NAMES = ("hips", "head") + tuple(
    f"{side}_{joint}" for side in ("left", "right") for joint in SIDE_ANCHORS)
OPTIONAL_ANCHORS = ("left_toe", "right_toe")

# Normalized names (namespace prefix dropped, lower case, no "_"/"-"/" ").
# "{s}" is "left"/"right", "{c}" is "l"/"r" (Bandai's suffix).
NAME_TABLES = {
    # CMU's converted ASF files (LeftUpLeg/LeftLeg/LeftFoot/LeftToeBase); Mixamo
    # uses the same names under a "mixamorig:" namespace, MotionBuilder rigs too.
    "cmu": {"hips": "hips", "head": "head", "shoulder": "{s}arm", "elbow": "{s}forearm",
            "wrist": "{s}hand", "hip": "{s}upleg", "knee": "{s}leg", "ankle": "{s}foot",
            "toe": "{s}toebase"},
    # CMU's 3ds Max style (LeftHip/LeftKnee/LeftAnkle/LeftToe, LeftCollar/LeftShoulder).
    "cmu-3dsmax": {"hips": "hips", "head": "head", "shoulder": "{s}shoulder", "elbow": "{s}elbow",
                   "wrist": "{s}wrist", "hip": "{s}hip", "knee": "{s}knee", "ankle": "{s}ankle",
                   "toe": "{s}toe"},
    # Bandai Namco Research Motion dataset (UpperArm_L, LowerLeg_R, ...).
    "bandai": {"hips": "hips", "head": "head", "shoulder": "upperarm{c}", "elbow": "lowerarm{c}",
               "wrist": "hand{c}", "hip": "upperleg{c}", "knee": "lowerleg{c}", "ankle": "foot{c}",
               "toe": "toes{c}"},
}

# Below this fraction of the character's size two points count as one place.
_COINCIDENT = 1e-3


def normalize_name(name: str) -> str:
    """``"mixamorig:LeftForeArm"`` -> ``"leftforearm"``, ``"UpperArm_L"`` -> ``"upperarml"``."""
    for separator in (":", "|"):
        name = name.rsplit(separator, 1)[-1]
    return "".join(ch for ch in name.lower() if ch not in "_- .")


class _Tree:
    """Parents, children, depths and subtrees of a skeleton, with a reference pose."""

    def __init__(self, skeleton, reference: np.ndarray):
        self.skeleton = skeleton
        self.parents = np.asarray(skeleton.parents)
        self.n = len(self.parents)
        self.children = [[] for _ in range(self.n)]
        for index, parent in enumerate(self.parents):
            if parent >= 0:
                self.children[parent].append(index)
        self.ref = np.asarray(reference, dtype=np.float64)
        if self.ref.shape != (self.n, 3):
            raise ValueError(f"rest_positions must have shape ({self.n}, 3), got {self.ref.shape}")
        size = float(np.ptp(self.ref, axis=0).max()) if self.n > 1 else 1.0
        self.size = size if size > 0 else 1.0
        self.eps = _COINCIDENT * self.size

    def path(self, top: int, bottom: int) -> list[int]:
        """Points from ``top`` down to ``bottom`` (``top`` must be an ancestor)."""
        out = [bottom]
        while out[-1] != top:
            parent = int(self.parents[out[-1]])
            if parent < 0:
                raise ValueError(f"{self.skeleton.names[top]!r} is not an ancestor of "
                                 f"{self.skeleton.names[bottom]!r}")
            out.append(parent)
        return out[::-1]

    def ancestors(self, index: int) -> list[int]:
        out = [index]
        while self.parents[out[-1]] >= 0:
            out.append(int(self.parents[out[-1]]))
        return out

    def lca(self, indices) -> int:
        indices = list(indices)
        common = self.ancestors(indices[0])
        for index in indices[1:]:
            chain = set(self.ancestors(index))
            common = [a for a in common if a in chain]
        return common[0]

    def subtree(self, index: int) -> list[int]:
        out, stack = [], [index]
        while stack:
            node = stack.pop()
            out.append(node)
            stack.extend(self.children[node])
        return sorted(out)

    def leaves(self, index: int) -> list[int]:
        return [i for i in self.subtree(index) if not self.children[i]]

    def apart(self, a: int, b: int) -> bool:
        return float(np.linalg.norm(self.ref[a] - self.ref[b])) > self.eps

    def moving_ancestor(self, index: int) -> int:
        """The nearest ancestor not at the same place as ``index``."""
        for ancestor in self.ancestors(index)[1:]:
            if self.apart(ancestor, index):
                return ancestor
        raise ValueError(f"no joint above {self.skeleton.names[index]!r} is apart from it")

    def distinct(self, chain: list[int]) -> list[int]:
        """``chain`` with each run of points at one place reduced to its deepest point
        (the joint whose rotation moves the next bone)."""
        out: list[int] = []
        for point in chain:
            if out and not self.apart(out[-1], point):
                out[-1] = point
            else:
                out.append(point)
        return out

    def bone_length(self, index: int) -> float:
        """Total length of the bones of ``index``'s subtree, with the bone into it."""
        points = self.subtree(index)
        parents = self.parents[points]
        has_parent = parents >= 0
        return float(np.linalg.norm(self.ref[np.asarray(points)[has_parent]] - self.ref[parents[has_parent]],
                                    axis=1).sum())

    def farthest(self, index: int) -> int:
        """The point of ``index``'s subtree farthest from it (a hand's finger tip)."""
        points = [p for p in self.subtree(index) if p != index] or [index]
        return points[int(np.argmax(np.linalg.norm(self.ref[points] - self.ref[index], axis=1)))]


def _anchors_from_names(skeleton) -> tuple[dict | None, str]:
    lookup = {}
    for index, name in enumerate(skeleton.names):
        if not skeleton.is_end_site[index]:
            lookup.setdefault(normalize_name(name), index)
    for rig, table in NAME_TABLES.items():
        anchors = {}
        for key in ANCHOR_NAMES:
            side, _, joint = key.partition("_")
            pattern = table[key] if key in table else table[joint]
            wanted = pattern.format(s=side, c=side[0])
            if wanted in lookup:
                anchors[key] = lookup[wanted]
            elif key not in OPTIONAL_ANCHORS:
                break
        else:
            if any(name.lower().startswith("mixamorig") for name in skeleton.names):
                rig = "mixamo"
            return anchors, f"names:{rig}"
    return None, ""


def _anchors_from_topology(tree: _Tree) -> dict:
    """Anchors from the hierarchy and the reference pose (Y up)."""
    names = tree.skeleton.names
    hips = int(np.flatnonzero(tree.parents < 0)[0])
    while len(tree.children[hips]) == 1:  # helper roots such as Bandai's joint_Root
        hips = tree.children[hips][0]
    if len(tree.children[hips]) < 2:
        raise ValueError("cannot find the hips: the hierarchy never branches")
    ref = tree.ref
    leaves = tree.leaves(hips)
    # Pose-free: the spine's branch (torso, head and both arms) holds the most
    # bone length; the legs are the next two branches (below a pelvis joint
    # when the hips have only the spine and that joint as children).
    size = {c: tree.bone_length(c) for c in tree.children[hips]}
    spine_child = max(size, key=size.get)
    others = sorted((c for c in size if c != spine_child), key=size.get, reverse=True)
    if len(others) == 1:
        pelvis = others[0]
        while len(tree.children[pelvis]) == 1:
            pelvis = tree.children[pelvis][0]
        others = sorted(tree.children[pelvis], key=tree.bone_length, reverse=True)
    if len(others) < 2:
        raise ValueError(f"cannot find two legs below {names[hips]!r}")
    legs = others[:2]
    leg_points = set(tree.subtree(legs[0])) | set(tree.subtree(legs[1]))

    def leg_joints(leg_root: int) -> dict:
        chain = tree.path(leg_root, tree.farthest(leg_root))
        # The thigh and the shin are the longest two successive bones of the leg,
        # whatever the pose: hip, knee and ankle are their ends.
        places = tree.distinct(chain)
        bones = np.linalg.norm(np.diff(ref[places], axis=0), axis=1)
        if len(bones) < 2:
            raise ValueError(f"the leg from {names[leg_root]!r} has fewer than two bones")
        first = int(np.argmax(bones[:-1] + bones[1:]))
        hip, knee, ankle = places[first], places[first + 1], places[first + 2]
        if tree.skeleton.is_end_site[ankle]:
            ankle = int(tree.parents[ankle])
        toes = [p for p in chain[chain.index(ankle) + 1:] if not tree.skeleton.is_end_site[p]]
        return {"hip": hip, "knee": knee, "ankle": ankle, "toe": toes[0] if toes else None,
                "tip": chain[-1]}

    legs = [leg_joints(leg) for leg in legs]
    # Forward: the toes point forward and bent knees stick out forward.
    forward = np.zeros(3)
    for leg in legs:
        toes = ref[leg["tip"]] - ref[leg["ankle"]]
        knee = ref[leg["knee"]] - (ref[leg["hip"]] + ref[leg["ankle"]]) / 2
        forward += (toes + 2.0 * knee) * np.array([1.0, 0.0, 1.0])
    if np.linalg.norm(forward) < tree.eps:
        forward = np.array([0.0, 0.0, 1.0])
    forward /= np.linalg.norm(forward)
    left_axis = np.cross([0.0, 1.0, 0.0], forward)

    rest = [leaf for leaf in leaves if leaf not in leg_points]
    if len(rest) < 3:
        raise ValueError("cannot find a head and two hands: fewer than three branches above the hips")
    # The hands: the two remaining tips farthest apart along the bones (a span of
    # two arms and the shoulders), which does not depend on the pose.
    reach = np.zeros(tree.n)
    for index, parent in enumerate(tree.parents):
        if parent >= 0:
            reach[index] = reach[parent] + np.linalg.norm(ref[index] - ref[parent])
    span = [(reach[a] + reach[b] - 2 * reach[tree.lca((a, b))], a, b)
            for k, a in enumerate(rest) for b in rest[k + 1:]]
    _, hand_l, hand_r = max(span)
    chest = tree.lca((hand_l, hand_r))
    arm_roots = [tree.path(chest, hand)[1] for hand in (hand_l, hand_r)]
    arm_points = set(tree.subtree(arm_roots[0])) | set(tree.subtree(arm_roots[1]))
    top_candidates = [leaf for leaf in rest if leaf not in arm_points]
    if not top_candidates:
        raise ValueError("cannot find the head: no branch above the chest besides the arms")
    top = max(top_candidates, key=lambda i: ref[i, 1])
    head = top if not tree.skeleton.is_end_site[top] else int(tree.parents[top])
    # A "head top" joint (Mixamo's HeadTop_End) sits a few centimeters from the
    # tip: the head is the joint below it.
    while (np.linalg.norm(ref[head] - ref[top]) < 0.04 * tree.size
           and tree.parents[head] >= 0 and tree.parents[head] != chest):
        head = int(tree.parents[head])

    def arm_joints(arm_root: int) -> dict:
        wrist = tree.lca(tree.leaves(arm_root))
        if tree.skeleton.is_end_site[wrist]:
            wrist = int(tree.parents[wrist])
        elbow = tree.moving_ancestor(wrist)
        shoulder = tree.moving_ancestor(elbow)
        return {"shoulder": shoulder, "elbow": elbow, "wrist": wrist}

    anchors = {"hips": hips, "head": head}
    # Left and right from the rest pose: of each pair of limbs, the one further
    # along the character's left axis (up x forward, forward from the feet).
    pairs = ((legs[0], legs[1], "hip"), (arm_joints(arm_roots[0]), arm_joints(arm_roots[1]), "shoulder"))
    for first, second, base in pairs:
        if np.dot(ref[first[base]] - ref[second[base]], left_axis) < 0:
            first, second = second, first
        for side, joints in (("left", first), ("right", second)):
            for key, value in joints.items():
                if key != "tip" and value is not None:
                    anchors[f"{side}_{key}"] = value
    missing = [key for key in ANCHOR_NAMES if key not in anchors and key not in OPTIONAL_ANCHORS]
    if missing:
        raise ValueError(f"the topology gives both limbs on one side; could not place {missing} "
                         f"(joints {[names[i] for i in (hand_l, hand_r)]})")
    return anchors


def _resolve(skeleton, value, what: str) -> int:
    if isinstance(value, (int, np.integer)):
        if not 0 <= int(value) < skeleton.n_points:
            raise ValueError(f"override {what}: point index {value} out of range")
        return int(value)
    try:
        return skeleton.index(value)
    except KeyError:
        raise ValueError(f"override {what}: no joint named {value!r} in this skeleton") from None


def body_map(skeleton, rest_positions=None, overrides=None, *, use_names: bool = True) -> BodyMap:
    """The body map of ``skeleton``: all 16 segments and all 8 limb groups.

    Parameters
    ----------
    skeleton : Skeleton
    rest_positions : array, shape (J, 3), optional
        A standing pose used to tell left from right and up from down when the
        names are unknown; by default the OFFSETs alone (the rest pose). Pass the
        first frame's positions for rigs whose rest pose is not a standing pose.
    overrides : dict, optional
        Any of: an anchor (``ANCHOR_NAMES``: ``"left_elbow": "LeftForeArm"``), a
        segment (``"left_hand": ("LeftHand", "LeftFingerTip")``), a group
        (``"head": {"root": "Neck", "center": "Head"}``). Joint names or indices.
    use_names : bool
        False skips the name tables and maps the rig from its topology alone.

    Returns
    -------
    BodyMap, with ``how`` = ``"names:<rig>"`` or ``"topology"`` (plus
    ``"+overrides"`` when any were applied).
    """
    from workbench.motion.kinematics import rest_positions as offsets_pose

    reference = offsets_pose(skeleton) if rest_positions is None else rest_positions
    tree = _Tree(skeleton, reference)
    overrides = dict(overrides or {})
    unknown = [k for k in overrides if k not in ANCHOR_NAMES and k not in SEGMENT_NAMES
               and k not in GROUP_NAMES]
    if unknown:
        raise ValueError(f"unknown body-map override {unknown[0]!r}; expected an anchor "
                         f"({', '.join(ANCHOR_NAMES)}), a segment or a group name")
    anchors, how = _anchors_from_names(skeleton) if use_names else (None, "")
    if anchors is None:
        anchors, how = _anchors_from_topology(tree), "topology"
    # The kind of an entry follows from its value ("head" names an anchor, a
    # segment and a group): a joint for an anchor, a pair for a segment, a dict
    # for a group.
    kinds = {"anchor": {}, "segment": {}, "group": {}}
    for key, value in overrides.items():
        kind = ("group" if isinstance(value, dict) else
                "segment" if isinstance(value, (tuple, list)) else "anchor")
        allowed = {"anchor": ANCHOR_NAMES, "segment": SEGMENT_NAMES, "group": GROUP_NAMES}[kind]
        if key not in allowed:
            raise ValueError(f"override {key!r}: a {kind} override ({type(value).__name__}) "
                             f"but {key!r} is not a {kind} name")
        kinds[kind][key] = value
    for key, value in kinds["anchor"].items():
        anchors[key] = _resolve(skeleton, value, key)
    segments, groups = _build(tree, anchors)
    for name, value in kinds["segment"].items():
        if len(value) != 2:
            raise ValueError(f"override {name}: a segment needs (proximal, distal)")
        segments[name] = Segment(name, _resolve(skeleton, value[0], name), _resolve(skeleton, value[1], name))
    for name, spec in kinds["group"].items():
        bad = set(spec) - {"root", "center"}
        if bad:
            raise ValueError(f"override {name}: only 'root' and 'center' can be set, not {sorted(bad)}")
        group = groups[name]
        root = _resolve(skeleton, spec.get("root", group.root), f"{name}.root")
        center = _resolve(skeleton, spec.get("center", group.center), f"{name}.center")
        points, chains = group.points, group.chains
        if root != group.root:
            points = tuple(tree.subtree(root))
            chains = tuple(tuple(tree.path(root, c[-1])) for c in group.chains if c[-1] in points)
        if center not in points:
            raise ValueError(f"override {name}: the center {skeleton.names[center]!r} is not in the group")
        groups[name] = LimbGroup(name, root, center, points, group.segments, chains)
    if overrides:
        how += "+overrides"
    return BodyMap(segments=segments, groups=groups, how=how)


def _build(tree: _Tree, anchors: dict) -> tuple[dict, dict]:
    a = {key: int(value) for key, value in anchors.items() if value is not None}
    for side in ("left", "right"):
        for top, bottom in (("shoulder", "elbow"), ("elbow", "wrist"), ("hip", "knee"), ("knee", "ankle")):
            tree.path(a[f"{side}_{top}"], a[f"{side}_{bottom}"])  # raises when not a chain
    hips, head = a["hips"], a["head"]
    chest = tree.lca((a["left_shoulder"], a["right_shoulder"]))
    spine_path = tree.path(hips, head)
    if chest not in spine_path:
        raise ValueError("the shoulders do not branch off the spine between the hips and the head")
    lower = spine_path[1:spine_path.index(chest) + 1]
    spine = next((p for p in lower if tree.apart(p, hips)), chest)
    upper = spine_path[spine_path.index(chest) + 1:]
    neck_base = upper[0] if upper else head
    chest_top = next((p for p in upper if tree.apart(p, chest)), head)
    head_top = tree.farthest(head)
    head_segment = (head, head_top) if tree.apart(head, head_top) else (chest_top, head)
    tips = {}
    for side in ("left", "right"):
        tips[f"{side}_hand"] = tree.farthest(a[f"{side}_wrist"])
        tips[f"{side}_foot"] = tree.farthest(a[f"{side}_ankle"])

    pairs = {
        "pelvis": (hips, spine), "abdomen": (spine if spine != chest else hips, chest),
        "chest": (chest, chest_top), "head": head_segment,
    }
    for side in ("left", "right"):
        pairs.update({
            f"{side}_upper_arm": (a[f"{side}_shoulder"], a[f"{side}_elbow"]),
            f"{side}_forearm": (a[f"{side}_elbow"], a[f"{side}_wrist"]),
            f"{side}_hand": (a[f"{side}_wrist"], tips[f"{side}_hand"]),
            f"{side}_thigh": (a[f"{side}_hip"], a[f"{side}_knee"]),
            f"{side}_shin": (a[f"{side}_knee"], a[f"{side}_ankle"]),
            f"{side}_foot": (a[f"{side}_ankle"], tips[f"{side}_foot"]),
        })
    segments = {name: Segment(name, int(pairs[name][0]), int(pairs[name][1])) for name in SEGMENT_NAMES}

    def chain(top: int, bottom: int) -> tuple:
        return tuple(int(p) for p in tree.path(top, bottom))

    def group(name, root, center, points, segs, chains):
        return LimbGroup(name, int(root), int(center), tuple(int(p) for p in sorted(points)),
                         tuple(segs), tuple(chains))

    groups = {}
    for side in ("left", "right"):
        shoulder, hip = a[f"{side}_shoulder"], a[f"{side}_hip"]
        groups[f"{side}_arm"] = group(
            f"{side}_arm", shoulder, a[f"{side}_elbow"], tree.subtree(shoulder),
            (f"{side}_upper_arm", f"{side}_forearm", f"{side}_hand"),
            [chain(shoulder, tips[f"{side}_hand"])])
        groups[f"{side}_leg"] = group(
            f"{side}_leg", hip, a[f"{side}_knee"], tree.subtree(hip),
            (f"{side}_thigh", f"{side}_shin", f"{side}_foot"),
            [chain(hip, tips[f"{side}_foot"])])
    leg_chains = [chain(hips, tips[f"{side}_foot"]) for side in ("left", "right")]
    both = {hips}
    for side, leg_chain in zip(("left", "right"), leg_chains):
        both |= set(leg_chain) | set(tree.subtree(a[f"{side}_hip"]))
    by_depth = lambda parts: [f"{side}_{part}" for part in parts for side in ("left", "right")]  # noqa: E731
    groups["both_legs"] = group("both_legs", hips, hips, both, by_depth(("thigh", "shin", "foot")), leg_chains)
    arm_chains = [chain(spine, tips[f"{side}_hand"]) for side in ("left", "right")]
    groups["upper_body"] = group(
        "upper_body", spine, chest, tree.subtree(spine),
        ["abdomen", "chest", "head"] + by_depth(("upper_arm", "forearm", "hand")),
        [chain(spine, head_top)] + arm_chains)
    groups["head"] = group("head", neck_base, head, tree.subtree(neck_base), ["head"],
                           [chain(neck_base, head_top)])
    groups["full_body"] = group(
        "full_body", hips, spine, tree.subtree(hips), SEGMENT_NAMES,
        [chain(hips, head_top)] + [chain(hips, tips[f"{side}_hand"]) for side in ("left", "right")]
        + leg_chains)
    return segments, groups
