"""Synthetic humanoid rigs for the tests: the naming styles and joint counts that
users bring (Mixamo's ``mixamorig:`` names, a 19-joint MotionBuilder-style rig, a
55-joint rig with fingers and opaque names), written as BVH text.

The layout is a T-pose in centimetres, Y up, facing +Z, so the character's left
is +X. Each rig moves: the arms and legs swing with sines so forward kinematics
and the exaggeration have something to work on.
"""

from __future__ import annotations

import numpy as np

# key, parent key, offset (cm). Left side only; the right side mirrors X.
_SPINE = [
    ("hips", None, (0.0, 95.0, 0.0)),
    ("spine", "hips", (0.0, 10.0, 0.0)),
    ("spine1", "spine", (0.0, 12.0, 0.0)),
    ("chest", "spine1", (0.0, 12.0, 0.0)),
    ("neck", "chest", (0.0, 14.0, 0.0)),
    ("head", "neck", (0.0, 9.0, 0.0)),
]
_ARM = [
    ("collar", "chest", (3.0, 11.0, 0.0)),
    ("upper_arm", "collar", (14.0, 0.0, 0.0)),
    ("forearm", "upper_arm", (28.0, 0.0, 0.0)),
    ("hand", "forearm", (25.0, 0.0, 0.0)),
]
_LEG = [
    ("thigh", "hips", (9.0, -5.0, 0.0)),
    ("shin", "thigh", (0.0, -42.0, 0.0)),
    ("foot", "shin", (0.0, -42.0, 0.0)),
    ("toe", "foot", (0.0, -5.0, 12.0)),
]
_END = {"head": (0.0, 18.0, 0.0), "hand": (8.0, 0.0, 0.0), "toe": (0.0, 0.0, 6.0)}
FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")

STYLES = {
    # key -> name; "{s}" is Left/Right.
    "mixamo": {
        "hips": "mixamorig:Hips", "spine": "mixamorig:Spine", "spine1": "mixamorig:Spine1",
        "chest": "mixamorig:Spine2", "neck": "mixamorig:Neck", "head": "mixamorig:Head",
        "head_top": "mixamorig:HeadTop_End",
        "collar": "mixamorig:{s}Shoulder", "upper_arm": "mixamorig:{s}Arm",
        "forearm": "mixamorig:{s}ForeArm", "hand": "mixamorig:{s}Hand",
        "finger": "mixamorig:{s}Hand{f}{k}",
        "thigh": "mixamorig:{s}UpLeg", "shin": "mixamorig:{s}Leg", "foot": "mixamorig:{s}Foot",
        "toe": "mixamorig:{s}ToeBase", "toe_top": "mixamorig:{s}Toe_End",
    },
    "motionbuilder": {
        "hips": "Hips", "spine": "Spine", "spine1": None, "chest": "Spine1", "neck": "Neck",
        "head": "Head", "head_top": None, "collar": "{s}Shoulder", "upper_arm": "{s}Arm",
        "forearm": "{s}ForeArm", "hand": "{s}Hand", "finger": None,
        "thigh": "{s}UpLeg", "shin": "{s}Leg", "foot": "{s}Foot", "toe": None, "toe_top": None,
    },
    "opaque": {
        "hips": "b", "spine": "b", "spine1": "b", "chest": "b", "neck": "b", "head": "b",
        "head_top": "b", "collar": "b", "upper_arm": "b", "forearm": "b", "hand": "b",
        "finger": "b", "thigh": "b", "shin": "b", "foot": "b", "toe": "b", "toe_top": "b",
    },
}


def _layout(style: str):
    """(name, parent index, offset, has_channels) of every joint, parents first."""
    table = STYLES[style]
    rows: list[list] = []
    where: dict = {}

    def add(key, name, parent_key, offset):
        if name is None:
            return
        if style == "opaque":
            name = f"Bone_{len(rows):03d}"
        parent = -1 if parent_key is None else where[parent_key]
        where[key] = len(rows)
        rows.append([name, parent, np.asarray(offset, dtype=float)])

    for key, parent, offset in _SPINE:
        if table.get(key) is None:  # a skipped joint: fold its offset into the child
            continue
        while parent is not None and table.get(parent) is None:
            parent = dict((k, p) for k, p, _ in _SPINE)[parent]
        extra = np.zeros(3)
        for skipped_key, skipped_parent, skipped_offset in _SPINE:
            if table.get(skipped_key) is None and skipped_parent == parent and key != skipped_key:
                extra += skipped_offset
        add(key, table[key], parent, np.asarray(offset) + extra)
    if table.get("head_top"):
        add("head_top", table["head_top"], "head", _END["head"])
    if table.get("jaw"):
        add("jaw", table["jaw"], "head", (0.0, 2.0, 8.0))
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        mirror = np.array([sign, 1.0, 1.0])

        def add_limb(limb, parent):
            for key, _, offset in limb:
                if table.get(key) is not None:
                    add(f"{side}{key}", table[key].format(s=side), parent, np.asarray(offset) * mirror)
                    parent = f"{side}{key}"
            return parent

        add_limb(_ARM, "chest")
        if table.get("finger"):
            for f_index, finger in enumerate(FINGERS):
                parent = f"{side}hand"
                base = np.array([8.0, 0.0, 4.0 - 2.0 * f_index]) * mirror
                for k in range(1, 4):
                    add(f"{side}{finger}{k}", table["finger"].format(s=side, f=finger, k=k),
                        parent, base if k == 1 else np.array([3.0, 0.0, 0.0]) * mirror)
                    parent = f"{side}{finger}{k}"
        parent = add_limb(_LEG, "hips")
        if table.get("toe_top"):
            add(f"{side}toe_top", table["toe_top"].format(s=side), parent, _END["toe"])
    return rows, where


def rig_bvh(style: str, n_frames: int = 40, frame_time: float = 1 / 30, scale: float = 1.0) -> str:
    """BVH text of a synthetic rig. ``scale`` multiplies every length (0.01 for metres)."""
    rows, where = _layout(style)
    children = [[] for _ in rows]
    for index, (_, parent, _) in enumerate(rows):
        if parent >= 0:
            children[parent].append(index)
    lines = ["HIERARCHY"]

    def end_offset(index):
        name = rows[index][0]
        for key, (dx, dy, dz) in _END.items():
            if where.get(f"Left{key}") == index:
                return (dx, dy, dz)
            if where.get(f"Right{key}") == index:
                return (-dx, dy, dz)
            if where.get(key) == index:
                return (dx, dy, dz)
        return (0.0, 0.0, 3.0) if "Hand" in name or style == "opaque" else (0.0, 0.0, 0.0)

    file_order = []  # joints in the order the file lists them (depth first)

    def write(index, depth):
        file_order.append(index)
        pad = "  " * depth
        name, parent, offset = rows[index]
        keyword = "ROOT" if parent < 0 else "JOINT"
        lines.append(f"{pad}{keyword} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {' '.join(f'{v * scale:.6f}' for v in offset)}")
        if parent < 0:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{pad}  CHANNELS 3 Zrotation Xrotation Yrotation")
        for child in children[index]:
            write(child, depth + 1)
        if not children[index]:
            lines.append(f"{pad}  End Site")
            lines.append(pad + "  {")
            lines.append(f"{pad}    OFFSET {' '.join(f'{v * scale:.6f}' for v in end_offset(index))}")
            lines.append(pad + "  }")
        lines.append(pad + "}")

    write(0, 0)
    t = np.arange(n_frames) * frame_time
    n_joints = len(rows)
    values = np.zeros((n_frames, 6 + 3 * (n_joints - 1)))
    values[:, 0] = 0.0
    values[:, 1] = 95.0 * scale
    values[:, 2] = 20.0 * scale * t
    phase = 2 * np.pi * t
    limbs = {where[f"{side}{key}"] for side in ("Left", "Right")
             for key in ("upper_arm", "forearm", "thigh", "shin") if f"{side}{key}" in where}
    knees = {where[f"{side}shin"] for side in ("Left", "Right") if f"{side}shin" in where}
    for position, index in enumerate(file_order[1:], start=1):
        column = 6 + 3 * (position - 1)
        amplitude = 25.0 if index in limbs else 3.0  # the limbs swing, the rest sways
        values[:, column + 1] = amplitude * np.sin(phase + 0.3 * index)  # X rotation
        if index in knees:  # knees bend one way only
            values[:, column + 1] = np.abs(values[:, column + 1])
        values[:, column] = 0.3 * amplitude * np.sin(0.7 * phase + index)  # Z rotation
    lines.append("MOTION")
    lines.append(f"Frames: {n_frames}")
    lines.append(f"Frame Time: {frame_time:.6f}")
    lines.extend(" ".join(f"{v:.6f}" for v in row) for row in values)
    return "\n".join(lines) + "\n"


def joint_count(style: str) -> int:
    return len(_layout(style)[0])
