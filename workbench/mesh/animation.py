"""The deformed character as plain arrays a 3D view turns into keyframe tracks.

The browser plays a whole clip from keyframe tracks (three.js AnimationMixer):
per segment a position track, a quaternion track and one track per morph
target weight; the geometry (rest vertices, normals, faces, the two morph
targets) is sent once. Nothing here imports a widget library: ``workbench.ui``
builds the pythreejs objects from these arrays.

Glossary (shapes)
-----------------
K keyframes (all F frames, or a thinned set at about ``max_fps`` that keeps
the first and the last), V vertices, T triangles per segment; lengths in meters
by default (``scale`` = the character's unit scale).

CharacterAnimation.times (K,) float32 seconds; each entry of ``segments`` is a
dict with name, vertices (V, 3), normals (V, 3), faces (T, 3) uint32,
morph_deltas (2, V, 3) (glTF's relative form), morph_targets (list of two
(V, 3) absolute positions, the form three.js r97 (pythreejs 2.4) expects:
base + delta), positions (K, 3), quaternions (K, 4) x y z w, weights (K, 2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.mesh.deform import morph_targets

__all__ = ["CharacterAnimation", "character_animation", "keyframes", "MORPH_TARGET_NAMES", "DEFAULT_MAX_FPS"]

#: the two morph targets of every segment, in order
MORPH_TARGET_NAMES = ("length", "girth")
#: keyframes per second sent to the browser (the display's rate; more only costs bytes)
DEFAULT_MAX_FPS = 30.0


def keyframes(n_frames: int, frame_time: float, max_fps: float | None = DEFAULT_MAX_FPS) -> np.ndarray:
    """Frame indices kept as keyframes, shape (K,): every ``step``-th frame (the step
    giving about ``max_fps`` per second; every frame when None) plus the last."""
    if n_frames < 1:
        raise ValueError(f"an animation needs at least one frame, got {n_frames}")
    if not frame_time > 0:
        raise ValueError(f"frame_time must be positive, got {frame_time}")
    if max_fps is not None and not max_fps > 0:
        raise ValueError(f"max_fps must be positive, got {max_fps}")
    step = 1 if max_fps is None else max(1, int(round(1.0 / (frame_time * max_fps))))
    return np.unique(np.append(np.arange(0, n_frames, step), n_frames - 1))


@dataclass(frozen=True, eq=False)
class CharacterAnimation:
    """See the module docstring for the shapes.

    Attributes
    ----------
    times : array of float32, shape (K,)
    frames : array of int, shape (K,), the frame each keyframe comes from
    duration : float, seconds (last frame's time)
    segments : list of dict, one per segment in ``SEGMENT_NAMES`` order
    target_names : tuple of str
    scale : float, view units per file unit
    """

    times: np.ndarray
    frames: np.ndarray
    duration: float
    segments: list
    target_names: tuple
    scale: float

    @property
    def names(self) -> tuple:
        return tuple(s["name"] for s in self.segments)

    def pose(self, key: int) -> tuple[dict, dict]:
        """The still pose at keyframe ``key``: (name -> (position (3,), quaternion (4,)),
        name -> weights (2,))."""
        transforms = {s["name"]: (s["positions"][key], s["quaternions"][key]) for s in self.segments}
        weights = {s["name"]: s["weights"][key] for s in self.segments}
        return transforms, weights


def character_animation(character, deformed, *, max_fps: float | None = DEFAULT_MAX_FPS,
                        scale: float | None = None) -> CharacterAnimation:
    """Arrays for keyframe tracks of a deformed character.

    Parameters
    ----------
    character : Character
    deformed : DeformedFrames
        From ``workbench.mesh.deform.deform``.
    max_fps : float or None
        Keyframes per second kept (None keeps every frame).
    scale : float, optional
        View units per file unit; default the character's unit scale (meters).
    """
    scale = character.unit_scale if scale is None else float(scale)
    frames = keyframes(deformed.n_frames, deformed.frame_time, max_fps)
    morph = morph_targets(character, deformed)
    positions = deformed.translations[frames] * scale
    quaternions = deformed.quaternions()[frames]
    weights = morph.weights[frames]
    segments = []
    for k, seg in enumerate(character.segments):
        base = (seg.vertices * scale).astype(np.float32)
        deltas = (np.stack([morph.length[k], morph.girth[k]]) * scale).astype(np.float32)
        segments.append({
            "name": seg.name,
            "vertices": base,
            "normals": seg.normals.astype(np.float32),
            "faces": seg.faces.astype(np.uint32),
            "morph_deltas": deltas,
            "morph_targets": [base + d for d in deltas],
            "positions": positions[:, k].astype(np.float32),
            "quaternions": quaternions[:, k].astype(np.float32),
            "weights": weights[:, k].astype(np.float32),
        })
    times = (frames * deformed.frame_time).astype(np.float32)
    return CharacterAnimation(times=times, frames=frames,
                              duration=float((deformed.n_frames - 1) * deformed.frame_time),
                              segments=segments, target_names=MORPH_TARGET_NAMES, scale=scale)
