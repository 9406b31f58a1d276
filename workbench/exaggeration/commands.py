"""``workbench exaggerate``: the paper in one command.

    workbench exaggerate CLIP.bvh --group right_arm --magnitude 3 --start 1 --duration 1 \\
        [--smooth] [--filter paper|caf] [--no-ground] -o OUT.bvh [--camera OUT.json] \\
        [--glb OUT.glb --expansion 2.0] [--json]
    workbench exaggerate CLIP.bvh --gesture REC.csv --model MODEL.json [--start 1] -o OUT.bvh

Pipeline: load the clip (units from its height) -> forward kinematics -> body map
-> exaggeration (the paper's velocity curves, their smooth variant, or the
Cartoon Animation Filter) -> ground constraint -> automatic camera -> BVH with
per-joint position channels (+ camera JSON, + glTF binary of the deformed
character). With ``--gesture`` the recording is recognised with the saved model
(the gesture picks the limb group), and measured (its size gives the
magnitude, its length the duration).

With ``--filter caf`` the amplitude of the filter is ``magnitude - 1`` so that
magnitude 1 leaves the clip unchanged for both methods.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

__all__ = ["register", "exaggerate_motion", "exaggerate_file", "order_from_gesture", "Outcome"]


def register(subparsers) -> None:
    from workbench.motion.bodymap import GROUP_NAMES

    p = subparsers.add_parser(
        "exaggerate", help="exaggerate a limb group of a BVH clip (paper sections 5-6)",
        description=__doc__.split("\n\n")[2] if __doc__ else None)
    p.add_argument("clip", help="the BVH clip")
    p.add_argument("--group", choices=GROUP_NAMES, help="the limb group")
    p.add_argument("--magnitude", type=float, help="B, the maximum of F(t) (1 changes nothing)")
    p.add_argument("--start", type=float, default=0.0, help="start of the window, seconds (default 0)")
    p.add_argument("--duration", type=float, help="length of the window, seconds")
    p.add_argument("--smooth", action="store_true", help="the variant with no velocity jump at the end")
    p.add_argument("--filter", choices=("paper", "caf"), default="paper",
                   help="the paper's velocity curves (default) or the Cartoon Animation Filter")
    p.add_argument("--no-ground", action="store_true", help="skip the ground constraint")
    p.add_argument("-o", "--output", required=True, help="the exaggerated clip, BVH")
    p.add_argument("--camera", help="write the automatic camera as JSON here")
    p.add_argument("--glb", help="write the deformed character as binary glTF here")
    p.add_argument("--expansion", type=float, default=2.0, help="mesh expansion factor F (default 2.0)")
    p.add_argument("--gesture", help="a recorded gesture (CSV): recognised and measured for the order")
    p.add_argument("--model", help="the saved recogniser for --gesture (JSON or NPZ)")
    p.add_argument("--vocabulary", help="folder with vocabulary.json mapping gestures to groups "
                                        "(default: the model's own map, then sample_data/gestures)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(handler=_run)


@dataclass(frozen=True, eq=False)
class Outcome:
    """Everything one exaggeration produced.

    motion : the clip; exported : the Motion written (position channels);
    result : ExaggerationResult (``positions`` after the ground constraint);
    ground : GroundResult or None; camera : CameraPlacement or None; summary : dict.
    """

    motion: object
    body_map: object
    result: object
    exported: object
    ground: object
    camera: object
    summary: dict


def _optional(module: str):
    """Import a stage that may not have landed yet; None when it is absent."""
    from importlib import import_module

    try:
        return import_module(module)
    except ModuleNotFoundError as error:
        if error.name != module:
            raise
        return None


def exaggerate_motion(motion, order, *, method: str = "paper", ground: bool = True,
                      camera: bool = True, body_map=None, export: bool = True):
    """Run the pipeline on a loaded Motion (no files). Returns an :class:`Outcome`
    (``exported`` is None when ``export`` is False)."""
    import numpy as np

    from workbench.exaggeration.caf import cartoon_filter
    from workbench.exaggeration.velocity import MAGNITUDE_LIMIT, exaggerate, segment_stretch
    from workbench.motion.bodymap import body_map as find_body_map
    from workbench.motion.bvh import motion_with_positions
    from workbench.motion.kinematics import forward_kinematics_full

    positions, rotations = forward_kinematics_full(motion)
    bmap = body_map if body_map is not None else find_body_map(motion.skeleton, positions[0])
    if method == "paper":
        result = exaggerate(positions, motion.frame_time, bmap, order)
    elif method == "caf":
        if not abs(order.magnitude) <= MAGNITUDE_LIMIT:
            raise ValueError(f"the magnitude must be within +-{MAGNITUDE_LIMIT:g}, got "
                             f"{order.magnitude!r}")
        result = cartoon_filter(positions, motion.frame_time, bmap, order, amplitude=order.magnitude - 1.0)
    else:
        raise ValueError(f"unknown method {method!r}; expected 'paper' or 'caf'")
    if not np.all(np.isfinite(result.positions)):
        # A huge magnitude on a large clip overflows: refused, never written as inf.
        raise ValueError(f"{motion.source}: the exaggeration overflows (magnitude "
                         f"{order.magnitude:g}); give a smaller magnitude")
    summary = {
        "clip": motion.source, "rig": bmap.how, "group": order.group, "magnitude": order.magnitude,
        "start_s": order.start, "duration_s": order.duration,
        "method": "smooth" if (method == "paper" and order.smooth) else method,
        "window_frames": list(result.window), "frames_exaggerated": result.frames_changed,
        "fallbacks": len(result.fallbacks),
        "fallback_reasons": {r: sum(f["reason"] == r for f in result.fallbacks)
                             for r in sorted({f["reason"] for f in result.fallbacks})},
        "unit_scale": motion.unit_scale,
    }
    ground_result = None
    adaptation_ground = _optional("workbench.adaptation.ground") if ground else None
    if ground and adaptation_ground is None:
        summary["ground"] = "skipped: workbench.adaptation.ground is not available"
    elif adaptation_ground is not None:
        ground_result = adaptation_ground.apply_ground_constraint(
            result.positions, result.original, feet=bmap, parents=motion.skeleton,
            unit_scale=motion.unit_scale, frame_time=motion.frame_time)
        result = replace(result, positions=ground_result.positions)
        summary["penetrations_fixed"] = {"frames_penetrating_before": int(ground_result.penetrating_before),
                                         "frames_corrected": int(ground_result.frames_corrected)}
        summary["ground"] = ground_result.summary()
    placement = None
    adaptation_camera = _optional("workbench.adaptation.camera") if camera else None
    if adaptation_camera is not None:
        placement = adaptation_camera.auto_camera(result.positions, motion.frame_time, bmap, order.group,
                                                  window=result.window, unit_scale=motion.unit_scale)
        summary["camera"] = placement.to_dict()
    elif camera:
        summary["camera"] = "skipped: workbench.adaptation.camera is not available"
    # What is written: after the ground constraint.
    stretch = segment_stretch(result, bmap)
    summary["frames_changed"] = result.frames_changed
    summary["largest_stretch"] = ({"segment": max(stretch, key=stretch.get), "ratio": max(stretch.values())}
                                  if stretch else None)
    exported = None
    if export:
        moved = np.abs(result.positions - result.original).max(axis=(0, 2)) > 0
        exported = motion_with_positions(motion, result.positions, np.flatnonzero(moved), rotations)
    return Outcome(motion, bmap, result, exported, ground_result, placement, summary)


def order_from_gesture(gesture_path, model_path, *, start: float = 0.0, smooth: bool = False,
                       vocabulary=None):
    """(ExaggerationOrder, info dict) from a recorded gesture and a saved recogniser."""
    from workbench.capture.io import load_manifest, load_recording, manifest_groups
    from workbench.exaggeration.velocity import ExaggerationOrder
    from workbench.motion.bodymap import GROUP_NAMES

    recognizer_module = _optional("workbench.recognition.recognizer")
    measure_module = _optional("workbench.capture.measure")
    missing = [name for name, module in (("workbench.recognition.recognizer", recognizer_module),
                                         ("workbench.capture.measure", measure_module)) if module is None]
    if missing:
        raise ValueError(f"--gesture needs {' and '.join(missing)}, which this installation does not have yet")
    if model_path is None:
        raise ValueError("--gesture needs --model MODEL.json (a recogniser saved by `workbench train`)")
    recognizer = recognizer_module.GestureRecognizer.load(model_path)
    recording = load_recording(gesture_path)
    prediction = recognizer.predict(recording)
    label = prediction.label if prediction.accepted else None
    if label is None:
        raise ValueError(f"{gesture_path}: the gesture was not recognised (closest: {prediction.best_label!r})")
    groups = dict(getattr(recognizer, "groups", None) or {})
    if label not in groups:
        folder = Path(vocabulary) if vocabulary else Path(__file__).resolve().parents[2] / "sample_data" / "gestures"
        manifest = load_manifest(folder) if folder.exists() else None
        groups.update(manifest_groups(manifest))
    group = label if label in GROUP_NAMES else groups.get(label)
    if group not in GROUP_NAMES:
        raise ValueError(f"{gesture_path}: gesture {label!r} is not mapped to a limb group "
                         f"(give --vocabulary FOLDER with a vocabulary.json, or use --group)")
    measurement = measure_module.measure(recording)
    order = ExaggerationOrder(group=group, magnitude=float(measurement.magnitude), start=float(start),
                              duration=float(measurement.duration_s), smooth=smooth)
    return order, {"gesture": label, "magnitude": measurement.magnitude,
                   "displacement_m": measurement.displacement_m, "duration_s": measurement.duration_s}


def exaggerate_file(clip, output, order, *, method="paper", ground=True, camera_path=None,
                    glb_path=None, expansion: float = 2.0) -> Outcome:
    """Load ``clip``, run :func:`exaggerate_motion`, write ``output`` (and the camera, the glb)."""
    from workbench.motion.bvh import load_bvh, save_bvh
    from workbench.storage import atomic_write, check_output

    # Every output is checked before the work starts (no device node, FIFO or folder).
    for path, what in ((output, "BVH file"), (camera_path, "camera file"), (glb_path, "glTF file")):
        if path is not None:
            check_output(path, what=what)
    motion = load_bvh(clip)
    try:
        outcome = exaggerate_motion(motion, order, method=method, ground=ground)
    except ValueError as error:  # a rig or an order that does not suit: say which clip
        message = str(error)
        raise ValueError(message if message.startswith(str(clip)) else f"{clip}: {message}") from None
    save_bvh(outcome.exported, output)
    outcome.summary["output"] = str(output)
    if camera_path is not None:
        if outcome.camera is None:
            raise ValueError("--camera needs workbench.adaptation.camera, which this installation does not have yet")
        atomic_write(camera_path, outcome.camera.to_json() + "\n", what="camera file")
        outcome.summary["camera_file"] = str(camera_path)
    if glb_path is not None:
        gltf = _optional("workbench.mesh.gltf")
        if gltf is None:
            raise ValueError("--glb needs workbench.mesh.gltf, which this installation does not have yet")
        gltf.export_glb(glb_path, outcome.result, outcome.body_map, motion.unit_scale,
                        expansion=expansion, camera=outcome.camera)
        outcome.summary["glb_file"] = str(glb_path)
    return outcome


def _run(args) -> int:
    from workbench.exaggeration.velocity import ExaggerationOrder

    info = {}
    if args.gesture:
        if args.group or args.magnitude is not None or args.duration is not None:
            raise ValueError("--gesture takes the group, magnitude and duration from the gesture; "
                             "leave out --group, --magnitude and --duration")
        order, info = order_from_gesture(args.gesture, args.model, start=args.start, smooth=args.smooth,
                                         vocabulary=args.vocabulary)
    else:
        missing = [f"--{name}" for name in ("group", "magnitude", "duration") if getattr(args, name) is None]
        if missing:
            raise ValueError(f"give {', '.join(missing)} (or --gesture REC.csv --model MODEL.json)")
        order = ExaggerationOrder(args.group, args.magnitude, args.start, args.duration, args.smooth)
    if args.expansion <= 0:
        raise ValueError(f"--expansion must be positive, got {args.expansion}")
    outcome = exaggerate_file(args.clip, args.output, order, method=args.filter, ground=not args.no_ground,
                              camera_path=args.camera, glb_path=args.glb, expansion=args.expansion)
    summary = {**outcome.summary, **({"from_gesture": info} if info else {})}
    if args.json:
        # No NaN or Infinity in the output: a value that overflowed is an error, not JSON.
        print(json.dumps(summary, default=float, allow_nan=False))
    else:
        stretch = summary["largest_stretch"]
        print(f"{summary['clip']}: {order.group} x{order.magnitude:g} over "
              f"[{order.start:g}, {order.start + order.duration:g}] s ({summary['method']}) -> {args.output}")
        print(f"  frames changed {summary['frames_changed']}, largest stretch "
              f"{stretch['segment']} x{stretch['ratio']:.2f}, fall-backs {summary['fallbacks']}"
              if stretch else f"  frames changed {summary['frames_changed']}")
        if "penetrations_fixed" in summary:
            fixed = summary["penetrations_fixed"]
            print(f"  ground: {fixed['frames_penetrating_before']} frames under the ground before, "
                  f"{fixed['frames_corrected']} frames corrected")
        if outcome.camera is not None:
            print(f"  camera at {[round(float(x), 3) for x in outcome.camera.position]} looking at "
                  f"{[round(float(x), 3) for x in outcome.camera.target]} ({outcome.camera.how})")
    return 0
