"""The exaggeration pipeline in one place, for the command line and the app.

    clip (BVH) -> forward kinematics -> body map -> exaggerate (paper, smooth or caf)
        -> ground constraint -> automatic camera -> deformed mesh -> exports

Every function takes and returns the stages' own objects (``Motion``,
``BodyMap``, ``ExaggerationResult``, ``GroundResult``, ``CameraPlacement``,
``DeformedFrames``), so a notebook can stop after any step. :func:`run` chains
them; :class:`Outcome` holds what it produced. ``Outcome.result`` is the *final*
result (after the ground constraint when it is on): the mesh, the camera and
every export read that one, and ``Outcome.exaggerated`` keeps the result from
before the correction for comparison.

The method is one word everywhere (``METHODS``):

- ``"paper"``  the paper's quadratic F(t) on the velocity curves (section 5.1);
- ``"smooth"`` its cubic variant with F = 1 at both ends of the window;
- ``"caf"``    the Cartoon Animation Filter, amplitude ``B - 1`` so that B = 1
  leaves the clip unchanged for all three.

The paper's F(t) keeps the displacement over the window, so after its peak it
falls below 1 (the limb slows down) and often below 0, the more so the longer
the window and the larger B: the joint then runs backwards along its path. :func:`negative_factor` finds those frames;
the command line reports them and the app marks them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from workbench.adaptation.camera import CAMERA_SIDES, DEFAULT_CAMERA_SIDE, auto_camera, classic_views
from workbench.adaptation.ground import apply_ground_constraint
from workbench.exaggeration.caf import cartoon_filter
from workbench.exaggeration.velocity import MAGNITUDE_LIMIT, ExaggerationOrder, exaggerate, segment_stretch
from workbench.mesh.character import build_character
from workbench.mesh.deform import DEFAULT_EXPANSION, deform
from workbench.mesh.gltf import export_glb as write_glb
from workbench.motion.bodymap import body_map as find_body_map
from workbench.motion.bvh import load_bvh, motion_with_positions, save_bvh
from workbench.motion.kinematics import forward_kinematics_full, rest_positions

__all__ = ["METHODS", "CAMERA_SIDES", "DEFAULT_CAMERA_SIDE", "Clip", "NegativeFactor", "Outcome",
           "load_clip", "prepare_clip", "check_method", "make_order", "exaggerate_clip", "negative_factor",
           "negative_factor_remedy",
           "ground_result", "place_camera", "comparison_views", "clip_character", "deform_character", "run", "exported_motion",
           "export_bvh", "export_glb"]

#: the three ways to exaggerate, in the order the app offers them
METHODS = ("paper", "smooth", "caf")


@dataclass(frozen=True, eq=False)
class Clip:
    """A loaded clip with what every later step needs.

    motion : Motion
    positions : array (F, P, 3)     global positions from forward kinematics, file units
    body_map : BodyMap
    rotations : array (F, J, 3, 3) or None
        Global joint rotations, kept for the BVH export (computed there when None).
    """

    motion: object
    positions: np.ndarray
    body_map: object
    rotations: np.ndarray | None = None

    @property
    def frame_time(self) -> float:
        return float(self.motion.frame_time)

    @property
    def unit_scale(self) -> float:
        """Meters per file unit."""
        return float(self.motion.unit_scale)


def prepare_clip(motion, body_map=None) -> Clip:
    """Forward kinematics and the body map (found from the first frame unless given)."""
    positions, rotations = forward_kinematics_full(motion)
    found = body_map if body_map is not None else find_body_map(motion.skeleton, positions[0])
    return Clip(motion, positions, found, rotations)


def load_clip(path, body_map=None) -> Clip:
    """:func:`prepare_clip` of a BVH file."""
    return prepare_clip(load_bvh(path), body_map)


def check_method(method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    return method


def make_order(group: str, magnitude: float, start: float, duration: float,
               method: str = "paper") -> ExaggerationOrder:
    """The stage's order for a method (``smooth`` picks the cubic variant)."""
    return ExaggerationOrder(group=group, magnitude=float(magnitude), start=float(start),
                             duration=float(duration), smooth=check_method(method) == "smooth")


def exaggerate_clip(positions, frame_time: float, body_map, order: ExaggerationOrder, method: str = "paper"):
    """Exaggerate positions (F, P, 3) with ``method`` -> ExaggerationResult.

    The order's ``smooth`` flag is set from the method, so the method alone decides.
    """
    check_method(method)
    order = replace(order, smooth=method == "smooth")
    if method == "caf":
        if not abs(order.magnitude) <= MAGNITUDE_LIMIT:
            raise ValueError(f"the magnitude must be within +-{MAGNITUDE_LIMIT:g}, got "
                             f"{order.magnitude!r}")
        # The filter has its own amplitude A (0: no change); B - 1 keeps "1 = unchanged".
        result = cartoon_filter(positions, frame_time, body_map, order, amplitude=order.magnitude - 1.0)
    else:
        result = exaggerate(positions, frame_time, body_map, order)
    if not np.all(np.isfinite(result.positions)):
        # A large magnitude on a large clip can overflow: refused, never written as inf.
        raise ValueError(f"the exaggeration overflows (magnitude {order.magnitude:g}); give a "
                         "smaller magnitude")
    return result


@dataclass(frozen=True)
class NegativeFactor:
    """Where the paper's F(t) is below 0: the joint moves backwards along its path.

    frames : array (F,) bool        frames where some coordinate of the group visibly runs backwards
    spans : tuple of (first, stop)  runs of such frames, ``stop`` exclusive
    minimum : float                 the lowest F among them (else the lowest F of the result)
    frame_time : float
    """

    frames: np.ndarray
    spans: tuple
    minimum: float
    frame_time: float

    def __bool__(self) -> bool:
        return bool(self.spans)

    @property
    def spans_seconds(self) -> list:
        """[[start, end], ...] in seconds, ``end`` the time of the last frame of the span."""
        return [[first * self.frame_time, (stop - 1) * self.frame_time] for first, stop in self.spans]

    def to_dict(self) -> dict:
        return {"frames": int(np.count_nonzero(self.frames)), "spans_s": self.spans_seconds,
                "minimum": float(self.minimum)}


#: a coordinate's F < 0 counts for :func:`negative_factor` when the backwards
#: speed it gives, |F v|, is at least this share of the group's peak speed
MIN_SPEED_SHARE = 0.05


def negative_factor(result, min_share: float = MIN_SPEED_SHARE) -> NegativeFactor:
    """The frames of ``result`` (an ExaggerationResult) where F(t) < 0 visibly.

    ``result.factor`` (F, P, 3) is 1 outside the window and the group, so only
    the exaggerated coordinates can contribute; the filter's factor is always 1.
    A coordinate with F < 0 moves backwards at the speed |F v| (``v`` from
    ``velocities_original``, relative to the group's root); where that is under
    ``min_share`` of the group's peak speed in the window, nothing visible runs
    backwards and the frame is not counted.
    """
    factor = np.asarray(result.factor)
    first, stop = result.window
    counted = np.zeros(factor.shape, dtype=bool)
    if result.velocities_original is not None and stop > first:
        velocity = np.asarray(result.velocities_original)
        changed = (factor[first:stop] != 1).any(axis=0)  # (P, 3) the exaggerated coordinates
        if changed.any():
            peak = np.abs(velocity[first:stop][:, changed]).max()
            backwards = np.abs(factor * velocity)
            counted[first:stop] = (factor[first:stop] < 0) & (backwards[first:stop] >= min_share * peak)
    below = counted.any(axis=(1, 2))
    edges = np.diff(np.concatenate([[0], below.astype(np.int8), [0]]))
    spans = tuple(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))
    minimum = float(factor[counted].min()) if counted.any() else float(factor.min(initial=1.0))
    return NegativeFactor(frames=below, spans=spans, minimum=minimum, frame_time=float(result.frame_time))


def negative_factor_remedy(method: str, magnitude: float) -> str:
    """What to do about F(t) < 0 with this method, in one sentence."""
    if method == "paper":
        return ("the smoothed variant returns to F = 1 at both ends and stays within [2 - B, B]"
                + (", so it never runs backwards" if magnitude <= 2 else ""))
    return f"a magnitude B <= 2 keeps F >= 0 (B is {magnitude:g})"


def ground_result(result, clip: Clip):
    """The ground constraint on a result -> (result with corrected positions, GroundResult)."""
    fixed = apply_ground_constraint(result.positions, result.original, feet=clip.body_map,
                                    parents=clip.motion.skeleton, unit_scale=clip.unit_scale,
                                    frame_time=float(result.frame_time))
    return replace(result, positions=fixed.positions), fixed


def place_camera(result, clip: Clip, group: str, *, distance_m: float | None = None, weighted: bool = False,
                 side: str = DEFAULT_CAMERA_SIDE):
    """The automatic camera on a (final) result's exaggeration window -> CameraPlacement.

    distance_m : camera to center of view in meters, None frames the whole character.
    weighted : the size-weighted sum of the paper (big links and fast motions count more).
    side : ``"facing"`` puts the camera on the side the character faces (the default),
        ``"paper"`` keeps the paper's D = -S/|S| as it comes out of the sum.
    """
    distance = None if distance_m is None else float(distance_m) / clip.unit_scale
    return auto_camera(result.positions, float(result.frame_time), clip.body_map, group, window=result.window,
                       distance=distance, weighted=weighted, side=side, unit_scale=clip.unit_scale)


def comparison_views(result, clip: Clip, group: str, *, distance_m: float | None = None) -> dict:
    """The classic front, side and top views of the same window -> {name: CameraPlacement}."""
    distance = None if distance_m is None else float(distance_m) / clip.unit_scale
    return classic_views(result.positions, clip.body_map, group, window=result.window, distance=distance,
                         unit_scale=clip.unit_scale)


def clip_character(clip: Clip):
    """The 16-segment character of a clip, built on its rest pose."""
    skeleton = clip.motion.skeleton
    return build_character(skeleton, clip.body_map, rest_positions(skeleton), clip.unit_scale)


def deform_character(character, result, clip: Clip, expansion: float = DEFAULT_EXPANSION):
    """The character deformed by the (final) result -> DeformedFrames."""
    return deform(character, result, clip.body_map, expansion=expansion)


@dataclass(frozen=True, eq=False)
class Outcome:
    """Everything one run of the pipeline produced.

    clip : Clip
    method : str                     one of METHODS
    exaggerated : ExaggerationResult before the ground constraint
    result : ExaggerationResult      the final one (after the ground constraint when it is on)
    ground : GroundResult or None
    camera : CameraPlacement or None
    negative : NegativeFactor        where F(t) < 0
    summary : dict                   JSON-ready numbers
    """

    clip: Clip
    method: str
    exaggerated: object
    result: object
    ground: object
    camera: object
    negative: NegativeFactor
    summary: dict

    @property
    def motion(self):
        return self.clip.motion

    @property
    def body_map(self):
        return self.clip.body_map

    @cached_property
    def exported(self):
        """The clip with per-joint position channels reproducing ``result.positions`` (a Motion)."""
        return exported_motion(self.result, self.clip)


def exported_motion(result, clip: Clip):
    """The clip as a Motion whose forward kinematics gives ``result.positions``: every
    point that moved gets position channels (``motion_with_positions``)."""
    moved = np.abs(result.positions - result.original).max(axis=(0, 2)) > 0
    return motion_with_positions(clip.motion, result.positions, np.flatnonzero(moved), clip.rotations)


def export_bvh(result, clip: Clip, path) -> Path:
    """Write the (final) result as BVH with per-joint position channels."""
    return save_bvh(exported_motion(result, clip), path)


def _summary(clip: Clip, order, method, result, fixed, placement, negative) -> dict:
    stretch = segment_stretch(result, clip.body_map)
    reasons = sorted({f["reason"] for f in result.fallbacks})
    summary = {
        "clip": clip.motion.source, "rig": clip.body_map.how, "group": order.group,
        "magnitude": order.magnitude, "start_s": order.start, "duration_s": order.duration, "method": method,
        "window_frames": list(result.window), "frames_changed": result.frames_changed,
        "fallbacks": len(result.fallbacks),
        "fallback_reasons": {r: sum(f["reason"] == r for f in result.fallbacks) for r in reasons},
        "unit_scale": clip.unit_scale,
        "negative_factor": negative.to_dict(),
        "largest_stretch": ({"segment": max(stretch, key=stretch.get), "ratio": max(stretch.values())}
                            if stretch else None),
        "ground": fixed.summary() if fixed is not None else "off",
    }
    if fixed is not None:
        summary["penetrations_fixed"] = {"frames_penetrating_before": int(fixed.penetrating_before),
                                         "frames_corrected": int(fixed.frames_corrected)}
    if placement is not None:
        summary["camera"] = placement.to_dict()
    return summary


def run(clip, order: ExaggerationOrder, method: str = "paper", *, ground: bool = True, camera: bool = True,
        camera_distance: float | None = None, weighted: bool = False,
        camera_side: str = DEFAULT_CAMERA_SIDE) -> Outcome:
    """Run the pipeline on a clip (a :class:`Clip`, or a Motion that is prepared first).

    Parameters
    ----------
    clip : Clip or Motion
    order : ExaggerationOrder
        Group, magnitude B, window; its ``smooth`` flag is replaced by ``method``.
    method : one of METHODS
    ground : apply the ground constraint
    camera : place the automatic camera
    camera_distance, weighted, camera_side : see :func:`place_camera` (distance in meters)
    """
    if not isinstance(clip, Clip):
        clip = prepare_clip(clip)
    check_method(method)
    order = replace(order, smooth=method == "smooth")
    exaggerated = exaggerate_clip(clip.positions, clip.frame_time, clip.body_map, order, method)
    result, fixed = ground_result(exaggerated, clip) if ground else (exaggerated, None)
    placement = (place_camera(result, clip, order.group, distance_m=camera_distance, weighted=weighted,
                              side=camera_side) if camera else None)
    negative = negative_factor(result)
    summary = _summary(clip, order, method, result, fixed, placement, negative)
    return Outcome(clip, method, exaggerated, result, fixed, placement, negative, summary)


def export_glb(result, clip: Clip, path, expansion: float = DEFAULT_EXPANSION, camera=None,
               character=None, *, swellings=None, extras: dict | None = None) -> Path:
    """The (final) result's deformed character, and the camera if given, as binary glTF
    (``swellings``: every order of a performance, see ``workbench.mesh.deform.deform``)."""
    character = clip_character(clip) if character is None else character
    return write_glb(path, result, clip.body_map, character, expansion=expansion, camera=camera,
                     swellings=swellings, extras=extras)
