"""Procedural sample clips on a standard skeleton: a walk cycle, a wave, a punch, a kick.

The workbench needs a default clip that anyone may redistribute; real
motion-capture clips come from the user. These are synthetic (sines and eased
poses, not captured motion) and labelled so in sample_data/README.md.

The standard skeleton uses CMU-style joint names (Hips, LeftUpLeg, LeftLeg,
LeftFoot, LeftToeBase, Spine, Spine1, Neck, Head, LeftShoulder, LeftArm,
LeftForeArm, LeftHand and the right side), 21 joints, centimeters, Y up, facing
+Z (the character's left is +X), a T-pose at rest with the toes on y = 0; in every frame of a clip the lowest
point is on y = 0 (to 1e-4).

Regenerate the files byte for byte with ``python -m workbench.motion.sample_clips
[FOLDER]`` (default sample_data/clips). Channel values are rounded to 1e-4 before
writing so the text does not depend on the last bit of the platform's ``sin``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from workbench.motion.skeleton import Motion, Skeleton
from workbench.resources import sample_clips

__all__ = ["CLIP_NAMES", "FRAME_TIME", "standard_skeleton", "make_clip", "write_sample_clips"]

CLIP_NAMES = ("walk", "wave", "punch", "kick")
FRAME_TIME = 1 / 30
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
# R = Rx Ry Rz: the Z rotation (raising or lowering an arm) acts first, then the
# X rotation swings the limb forward or back in its parent's frame.
JOINT_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
HIP_HEIGHT = 93.0

# name, parent, offset (cm); "_end" points are End Sites.
_LAYOUT = [
    ("Hips", None, (0.0, 0.0, 0.0)),
    ("LeftUpLeg", "Hips", (9.0, -5.0, 0.0)),
    ("LeftLeg", "LeftUpLeg", (0.0, -42.0, 0.0)),
    ("LeftFoot", "LeftLeg", (0.0, -41.0, 0.0)),
    ("LeftToeBase", "LeftFoot", (0.0, -5.0, 12.0)),
    ("LeftToeBase_end", "LeftToeBase", (0.0, 0.0, 6.0)),
    ("RightUpLeg", "Hips", (-9.0, -5.0, 0.0)),
    ("RightLeg", "RightUpLeg", (0.0, -42.0, 0.0)),
    ("RightFoot", "RightLeg", (0.0, -41.0, 0.0)),
    ("RightToeBase", "RightFoot", (0.0, -5.0, 12.0)),
    ("RightToeBase_end", "RightToeBase", (0.0, 0.0, 6.0)),
    ("Spine", "Hips", (0.0, 10.0, 0.0)),
    ("Spine1", "Spine", (0.0, 16.0, 0.0)),
    ("Neck", "Spine1", (0.0, 22.0, 0.0)),
    ("Head", "Neck", (0.0, 10.0, 0.0)),
    ("Head_end", "Head", (0.0, 18.0, 0.0)),
    ("LeftShoulder", "Spine1", (3.0, 18.0, 0.0)),
    ("LeftArm", "LeftShoulder", (13.0, 0.0, 0.0)),
    ("LeftForeArm", "LeftArm", (28.0, 0.0, 0.0)),
    ("LeftHand", "LeftForeArm", (25.0, 0.0, 0.0)),
    ("LeftHand_end", "LeftHand", (12.0, 0.0, 0.0)),
    ("RightShoulder", "Spine1", (-3.0, 18.0, 0.0)),
    ("RightArm", "RightShoulder", (-13.0, 0.0, 0.0)),
    ("RightForeArm", "RightArm", (-28.0, 0.0, 0.0)),
    ("RightHand", "RightForeArm", (-25.0, 0.0, 0.0)),
    ("RightHand_end", "RightHand", (-12.0, 0.0, 0.0)),
]


def standard_skeleton() -> Skeleton:
    """The 21-joint standard skeleton (plus 5 End Sites)."""
    names = tuple(row[0] for row in _LAYOUT)
    parents = np.array([-1 if p is None else names.index(p) for _, p, _ in _LAYOUT], dtype=np.int64)
    is_end = np.array([n.endswith("_end") for n in names])
    channels = tuple(() if end else (ROOT_CHANNELS if p < 0 else JOINT_CHANNELS)
                     for p, end in zip(parents, is_end))
    offsets = np.array([o for _, _, o in _LAYOUT], dtype=np.float64)
    return Skeleton(names=names, parents=parents, offsets=offsets, channels=channels, is_end_site=is_end)


def _ease(t: np.ndarray, start: float, stop: float) -> np.ndarray:
    """0 before ``start``, 1 after ``stop``, smoothstep between."""
    u = np.clip((t - start) / (stop - start), 0.0, 1.0)
    return u * u * (3 - 2 * u)


def _pulse(t, rise, hold, fall, end):
    return _ease(t, rise, hold) * (1 - _ease(t, fall, end))


class _Channels:
    """Channel values (F, C) addressed by joint and channel name."""

    def __init__(self, skeleton: Skeleton, n_frames: int):
        self.values = np.zeros((n_frames, sum(len(c) for c in skeleton.channels)))
        self.columns, start = {}, 0
        for name, chans in zip(skeleton.names, skeleton.channels):
            for i, channel in enumerate(chans):
                self.columns[(name, channel)] = start + i
            start += len(chans)

    def __setitem__(self, key, value):
        self.values[:, self.columns[key]] = value

    def __getitem__(self, key):
        return self.values[:, self.columns[key]]


def _arms_down(c: _Channels, sides=("Left", "Right")):
    for side in sides:
        c[f"{side}Arm", "Zrotation"] = -72.0 if side == "Left" else 72.0
        c[f"{side}ForeArm", "Zrotation"] = -8.0 if side == "Left" else 8.0


def _stance(c: _Channels, sides=("Left", "Right")):
    """A relaxed standing posture with depth (seen from the side it is not a
    flat line): chest a little forward, head up, arms hanging slightly in
    front with the elbows bent, knees soft, one foot a little ahead."""
    c["Spine", "Xrotation"] = 5.0
    c["Neck", "Xrotation"] = 8.0
    c["Head", "Xrotation"] = -10.0
    for side in sides:
        c[f"{side}Arm", "Xrotation"] = c[f"{side}Arm", "Xrotation"] - 18.0
        c[f"{side}ForeArm", "Xrotation"] = c[f"{side}ForeArm", "Xrotation"] - 30.0
    c["LeftUpLeg", "Xrotation"] = c["LeftUpLeg", "Xrotation"] - 12.0
    c["LeftLeg", "Xrotation"] = c["LeftLeg", "Xrotation"] + 14.0
    c["LeftFoot", "Xrotation"] = c["LeftFoot", "Xrotation"] - 2.0
    c["RightUpLeg", "Xrotation"] = c["RightUpLeg", "Xrotation"] + 6.0
    c["RightLeg", "Xrotation"] = c["RightLeg", "Xrotation"] + 6.0
    c["RightFoot", "Xrotation"] = c["RightFoot", "Xrotation"] - 12.0


# The walk: feet planted on the floor during stance (they do not move at all),
# swung forward in between, and the legs found from the feet by two-bone
# inverse kinematics in the walking plane, as an animator keys a walk: contact
# and passing positions first, the legs follow.
WALK_CYCLE = 1.1        # seconds per cycle (two steps)
WALK_SPEED = 100.0      # cm/s
WALK_STANCE = 0.6       # fraction of the cycle a foot is on the floor (a walk's duty factor)
WALK_LIFT = 10.0        # cm, the swinging ankle's highest point above its stance height
THIGH, SHIN = 42.0, 41.0
ANKLE_HEIGHT = 5.0      # a flat foot's ankle above the floor (the toe joint's drop)


def _foot_track(t, offset):
    """(z, y) of an ankle in cm, and True where the foot is in stance: a foot
    plants at the front of its stride and stays there until the body has passed
    over it, then swings (eased in and out) to the next plant while lifting."""
    cycles = t / WALK_CYCLE + offset
    k, u = np.floor(cycles), cycles - np.floor(cycles)
    stride = WALK_SPEED * WALK_CYCLE
    plant = WALK_SPEED * (k - offset) * WALK_CYCLE + WALK_SPEED * WALK_STANCE * WALK_CYCLE / 2
    swing = np.clip((u - WALK_STANCE) / (1 - WALK_STANCE), 0.0, 1.0)
    stance = u < WALK_STANCE
    z = plant + stride * swing * swing * (3 - 2 * swing)
    y = ANKLE_HEIGHT + WALK_LIFT * np.sin(np.pi * swing) ** 2
    return z, y, stance


def _leg_angles(hip_z, hip_y, ankle_z, ankle_y):
    """Thigh and knee X rotations (degrees) that put the ankle at (ankle_z, ankle_y):
    the thigh swings forward by alpha from hanging straight down, the knee bends
    back by beta (law of cosines), the leg a little short of straight at most."""
    dz, dy = ankle_z - hip_z, ankle_y - hip_y
    reach = np.minimum(np.hypot(dz, dy), 0.995 * (THIGH + SHIN))
    toward = np.arctan2(dz, -dy)
    thigh = np.arccos(np.clip((THIGH ** 2 + reach ** 2 - SHIN ** 2) / (2 * THIGH * reach), -1, 1))
    knee = np.pi - np.arccos(np.clip((THIGH ** 2 + SHIN ** 2 - reach ** 2) / (2 * THIGH * SHIN), -1, 1))
    alpha = toward + thigh
    return -np.degrees(alpha), np.degrees(knee)


def _walk(t, c):
    hip_z = WALK_SPEED * t
    feet = {side: _foot_track(t, offset) for side, offset in (("Left", 0.0), ("Right", 0.5))}
    # The body is as high as the planted feet let the legs reach (98 % of the
    # leg), so it rises over a planted foot and dips when both are down.
    reach = 0.98 * (THIGH + SHIN)
    height = np.full_like(t, 0.97 * (THIGH + SHIN) + ANKLE_HEIGHT)
    for z, y, stance in feet.values():
        lift = y + np.sqrt(np.maximum(reach ** 2 - (z - hip_z) ** 2, 0.0))
        height = np.where(stance, np.minimum(height, lift), height)
    hip_joint = height  # the thigh's top; the root (Hips) is 5 cm above it
    c["Hips", "Zposition"] = hip_z
    c["Hips", "Yposition"] = height + 5.0
    for side, (z, y, stance) in feet.items():
        thigh, knee = _leg_angles(hip_z, hip_joint, z, y)
        c[f"{side}UpLeg", "Xrotation"] = thigh
        c[f"{side}Leg", "Xrotation"] = knee
        c[f"{side}Foot", "Xrotation"] = -(thigh + knee)  # the foot stays flat
        # Arms swing against the legs: the left arm back while the left foot is forward.
        u = 2 * np.pi * (t / WALK_CYCLE + (0.0 if side == "Left" else 0.5))
        c[f"{side}Arm", "Xrotation"] = 16.0 * np.cos(u) - 4.0
        c[f"{side}ForeArm", "Xrotation"] = -14.0 - 8.0 * np.cos(u)
    _arms_down(c)
    w = 2 * np.pi * t / WALK_CYCLE
    c["Spine", "Xrotation"] = 4.0
    c["Spine1", "Yrotation"] = -5.0 * np.sin(w)
    c["Neck", "Xrotation"] = -4.0


def _wave(t, c):
    up = _pulse(t, 0.3, 0.9, 2.7, 3.3)
    _arms_down(c, ("Left",))
    c["RightArm", "Zrotation"] = 72.0 * (1 - up) - 55.0 * up
    c["RightForeArm", "Zrotation"] = 8.0 * (1 - up) + up * (-55.0 + 28.0 * np.sin(2 * np.pi * 1.8 * t))
    c["RightHand", "Zrotation"] = up * 10.0 * np.sin(2 * np.pi * 1.8 * t - 0.6)
    c["Hips", "Yposition"] = HIP_HEIGHT
    c["Head", "Zrotation"] = 6.0 * up
    _stance(c, ("Left",))
    # the waving arm in front of the body, not in the shoulders' plane
    c["RightArm", "Xrotation"] = -18.0 * (1 - up) + 25.0 * up
    c["RightForeArm", "Xrotation"] = -30.0 * (1 - up) + 10.0 * up


def _punch(t, c):
    guard = _pulse(t, 0.2, 0.7, 2.6, 3.2)
    hit = _pulse(t, 1.2, 1.42, 1.6, 2.0)
    _arms_down(c)
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        c[f"{side}Arm", "Zrotation"] = sign * (-72.0 * (1 - guard) - 62.0 * guard)
        c[f"{side}Arm", "Yrotation"] = -sign * 55.0 * guard
        c[f"{side}ForeArm", "Yrotation"] = -sign * 110.0 * guard
    # The right arm shoots forward (+Z) and comes back.
    c["RightArm", "Yrotation"] = 55.0 * guard + 35.0 * hit
    c["RightArm", "Zrotation"] = 72.0 * (1 - guard) + 62.0 * guard - 52.0 * hit
    c["RightForeArm", "Yrotation"] = 110.0 * guard * (1 - hit)
    c["Spine1", "Yrotation"] = 18.0 * hit
    c["Hips", "Yposition"] = HIP_HEIGHT - 3.0 * guard
    c["LeftLeg", "Xrotation"] = 8.0 * guard
    c["RightLeg", "Xrotation"] = 8.0 * guard
    c["Spine", "Xrotation"] = 5.0 + 4.0 * hit
    c["Neck", "Xrotation"] = 6.0
    # the guard's left foot forward, the right back (a fighting stance)
    c["LeftUpLeg", "Xrotation"] = -14.0 * guard
    c["LeftLeg", "Xrotation"] = 8.0 * guard + 12.0 * guard
    c["RightUpLeg", "Xrotation"] = 10.0 * guard
    c["RightFoot", "Xrotation"] = -10.0 * guard


def _kick(t, c):
    chamber = _pulse(t, 0.5, 1.1, 1.9, 2.5)
    extend = _pulse(t, 1.1, 1.35, 1.5, 1.9)
    _arms_down(c)
    c["LeftArm", "Zrotation"] = -72.0 + 30.0 * chamber
    c["RightArm", "Zrotation"] = 72.0 - 30.0 * chamber
    c["RightUpLeg", "Xrotation"] = -75.0 * chamber - 10.0 * extend
    c["RightLeg", "Xrotation"] = 95.0 * chamber * (1 - extend)
    c["RightFoot", "Xrotation"] = 20.0 * extend
    c["LeftLeg", "Xrotation"] = 10.0 * chamber
    c["Spine", "Xrotation"] = -10.0 * chamber + 5.0
    c["Hips", "Yposition"] = HIP_HEIGHT - 2.0 * chamber
    c["Neck", "Xrotation"] = 8.0
    # arms held in front for balance, the standing knee soft
    for side in ("Left", "Right"):
        c[f"{side}Arm", "Xrotation"] = -20.0 - 15.0 * chamber
        c[f"{side}ForeArm", "Xrotation"] = -35.0
    c["LeftUpLeg", "Xrotation"] = -6.0
    c["LeftLeg", "Xrotation"] = 10.0 * chamber + 8.0


_MAKERS = {"walk": (_walk, 4.4), "wave": (_wave, 3.6), "punch": (_punch, 3.4), "kick": (_kick, 3.0)}


def make_clip(name: str) -> Motion:
    """One procedural clip as a Motion (centimeters, 30 fps)."""
    try:
        maker, duration = _MAKERS[name]
    except KeyError:
        raise ValueError(f"unknown sample clip {name!r}; expected one of {', '.join(CLIP_NAMES)}") from None
    skeleton = standard_skeleton()
    n_frames = int(round(duration / FRAME_TIME))
    t = np.arange(n_frames) * FRAME_TIME
    channels = _Channels(skeleton, n_frames)
    channels["Hips", "Yposition"] = HIP_HEIGHT
    maker(t, channels)
    # Stand on the floor: lift or lower the hips so the lowest point is on y = 0.
    from workbench.motion.kinematics import forward_kinematics_values

    lowest = forward_kinematics_values(skeleton, channels.values)[..., 1].min(axis=1)
    channels["Hips", "Yposition"] = channels["Hips", "Yposition"] - lowest
    values = np.round(channels.values, 4) + 0.0  # + 0.0 turns -0.0 into 0.0
    return Motion(skeleton=skeleton, values=values, frame_time=FRAME_TIME, unit_scale=0.01,
                  source=f"synthetic:{name}", metadata={"unit": "cm", "synthetic": True})


def default_folder() -> Path:
    return sample_clips()


def write_sample_clips(folder=None) -> list[Path]:
    """Write walk.bvh, wave.bvh, punch.bvh, kick.bvh into ``folder``; returns the paths."""
    from workbench.motion.bvh import save_bvh

    folder = default_folder() if folder is None else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [save_bvh(make_clip(name), folder / f"{name}.bvh") for name in CLIP_NAMES]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    for path in write_sample_clips(argv[0] if argv else None):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
