"""Arrays -> keyframe-track descriptions for the 3D views (pure numpy, no widgets).

A whole clip is sent to the browser once, as keyframe tracks that three.js plays
with an AnimationMixer (``workbench.ui.view3d`` turns these dicts into pythreejs
``VectorKeyframeTrack`` / ``QuaternionKeyframeTrack`` / ``NumberKeyframeTrack``).
Keeping the conversion here lets it be tested without a widget library.

Glossary (shapes)
-----------------
F   frames of the clip, P points (joints and End Sites), K keyframes (F, or fewer
    when the clip is thinned to ``max_fps``), B bones (one per point with a parent)

positions  (F, P, 3) world positions, already in the view's units (meters)
times      (K,) float32 seconds
track      dict(name="<node>.<property>", kind="vector" | "quaternion" | "number",
           times (K,) float32, values (K * width,) float32 flattened as three.js wants)

A bone is drawn as a unit cylinder standing on +Y from 0 to 1; its node sits at
the parent point, turned by the quaternion taking +Y onto the bone and scaled
along Y by the bone's length, so three tracks per bone (position, quaternion,
scale) place it in every frame.
"""

from __future__ import annotations

import numpy as np

from workbench.checks import check_positions
from workbench.mesh.animation import DEFAULT_MAX_FPS
from workbench.mesh.animation import keyframes as keyframe_indices
from workbench.motion.rotations import look_at_quaternion, shortest_arc_quaternions

__all__ = [
    "keyframe_indices", "bone_pairs", "quaternions_from_y", "skeleton_tracks",
    "morph_weight_tracks", "transform_tracks", "track_bytes", "look_at_quaternion",
]

_EPS = 1e-9


def bone_pairs(parents) -> np.ndarray:
    """(B, 2) int array of (parent, child) point indices, children in point order."""
    parents = np.asarray(parents, dtype=np.int64).reshape(-1)
    children = np.flatnonzero(parents >= 0)
    return np.stack([parents[children], children], axis=1) if children.size else np.zeros((0, 2), np.int64)


def quaternions_from_y(directions) -> np.ndarray:
    """Unit quaternions (x, y, z, w) turning +Y onto each direction.

    Parameters
    ----------
    directions : array, shape (..., 3); need not be normalized. A zero vector
        gives the identity; a direction along -Y a half turn about X.

    Returns
    -------
    array, shape (..., 4)
    """
    d = np.asarray(directions, dtype=np.float64)
    length = np.linalg.norm(d, axis=-1, keepdims=True)
    unit = np.where(length > _EPS, d / np.maximum(length, _EPS), [0.0, 1.0, 0.0])
    return shortest_arc_quaternions([0.0, 1.0, 0.0], unit, perpendicular=[1.0, 0.0, 0.0])


def _track(name: str, kind: str, times: np.ndarray, values: np.ndarray) -> dict:
    return {"name": name, "kind": kind, "times": times.astype(np.float32),
            "values": np.ascontiguousarray(values, dtype=np.float32).reshape(-1)}


def skeleton_tracks(positions, frame_time: float, parents, *, prefix: str = "",
                    max_fps: float | None = DEFAULT_MAX_FPS) -> dict:
    """Keyframe tracks placing every joint sphere and bone of a skeleton.

    Parameters
    ----------
    positions : array, shape (F, P, 3), in the view's units
    frame_time : float, seconds per frame
    parents : array, shape (P,), -1 for the root
    prefix : str, put before every node name (``"x"`` for the exaggerated
        skeleton, ``"o"`` for the ghost), so two skeletons share one mixer
    max_fps : float or None, thin the keyframes to about this rate

    Returns
    -------
    dict with ``times`` (K,), ``duration`` (seconds), ``joints`` (list of node
    names, P), ``bones`` (list of (node name, parent, child)), ``tracks`` (list
    of track dicts: P position tracks, then per bone position, quaternion, scale)
    """
    positions = check_positions(positions)
    parents = np.asarray(parents, dtype=np.int64).reshape(-1)
    if parents.shape[0] != positions.shape[1]:
        raise ValueError(f"parents has {parents.shape[0]} entries for {positions.shape[1]} points")
    keep = keyframe_indices(positions.shape[0], frame_time, max_fps)
    times = keep * float(frame_time)
    frames = positions[keep]                                   # (K, P, 3)
    joints = [f"{prefix}j{i}" for i in range(frames.shape[1])]
    tracks = [_track(f"{name}.position", "vector", times, frames[:, i]) for i, name in enumerate(joints)]
    bones = []
    pairs = bone_pairs(parents)
    if pairs.size:
        start = frames[:, pairs[:, 0]]                         # (K, B, 3)
        vector = frames[:, pairs[:, 1]] - start
        quaternions = quaternions_from_y(vector)               # (K, B, 4)
        lengths = np.linalg.norm(vector, axis=-1)              # (K, B)
        for b, (parent, child) in enumerate(pairs):
            name = f"{prefix}b{child}"
            bones.append((name, int(parent), int(child)))
            scale = np.stack([np.ones_like(lengths[:, b]), np.maximum(lengths[:, b], 1e-6),
                              np.ones_like(lengths[:, b])], axis=-1)
            tracks += [_track(f"{name}.position", "vector", times, start[:, b]),
                       _track(f"{name}.quaternion", "quaternion", times, quaternions[:, b]),
                       _track(f"{name}.scale", "vector", times, scale)]
    return {"times": times.astype(np.float32), "duration": float((positions.shape[0] - 1) * frame_time),
            "joints": joints, "bones": bones, "tracks": tracks}


def transform_tracks(name: str, times, positions, quaternions) -> list[dict]:
    """Position (K, 3) and quaternion (K, 4, x y z w) tracks of one node."""
    times = np.asarray(times, dtype=np.float64)
    positions = np.asarray(positions, dtype=np.float64)
    quaternions = np.asarray(quaternions, dtype=np.float64)
    if positions.shape != (times.shape[0], 3) or quaternions.shape != (times.shape[0], 4):
        raise ValueError(f"{name}: expected positions ({times.shape[0]}, 3) and quaternions "
                         f"({times.shape[0]}, 4), got {positions.shape} and {quaternions.shape}")
    return [_track(f"{name}.position", "vector", times, positions),
            _track(f"{name}.quaternion", "quaternion", times, quaternions)]


def morph_weight_tracks(name: str, times, weights) -> list[dict]:
    """One NumberKeyframeTrack per morph target of a mesh node.

    weights : array, shape (K, M), the influence of each of the M targets.
    """
    times = np.asarray(times, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64)
    if weights.ndim != 2 or weights.shape[0] != times.shape[0]:
        raise ValueError(f"{name}: weights must have shape ({times.shape[0]}, M), got {weights.shape}")
    return [_track(f"{name}.morphTargetInfluences[{m}]", "number", times, weights[:, m])
            for m in range(weights.shape[1])]


def track_bytes(tracks) -> int:
    """Bytes of keyframe data in a list of track dicts (what goes to the browser)."""
    return int(sum(t["times"].nbytes + t["values"].nbytes for t in tracks))
