"""``workbench exaggerate``: the paper in one command.

    workbench exaggerate CLIP.bvh --group right_arm --magnitude 3 --start 1 --duration 1 \\
        [--method paper|smooth|caf] [--no-ground] -o OUT.bvh [--camera OUT.json] \\
        [--distance M] [--weighted] [--camera-side facing|paper] \\
        [--glb OUT.glb --expansion 2.0] [--json]
    workbench exaggerate CLIP.bvh --gesture REC.csv --model MODEL.json [--start 1] -o OUT.bvh
    workbench exaggerate CLIPS/ --group ... -o OUT/ [--jobs N] [--scheduler ADDRESS] [--no-resume]

The clip runs through the pipeline of ``workbench.pipeline.core``: forward
kinematics -> body map -> exaggeration (the paper's velocity curves, their
smooth variant, or the Cartoon Animation Filter) -> ground constraint ->
automatic camera -> BVH with per-joint position channels (+ camera JSON, + glTF
binary of the deformed character). With ``--gesture`` the recording is
recognized with the saved model (the gesture picks the limb group) and measured
(its size gives the magnitude, its length the duration).

The paper's F(t) falls below 0 after its peak on long windows (the limb runs
backwards along its path); the command says where, and ``--method smooth`` is
the variant that stays between 2 - B and B.
"""

from __future__ import annotations

import json
from pathlib import Path

from workbench.adaptation.camera import CAMERA_SIDES, DEFAULT_CAMERA_SIDE
from workbench.mesh.deform import DEFAULT_EXPANSION
from workbench.motion.bodymap import GROUP_NAMES
from workbench.pipeline.core import METHODS
from workbench.resources import sample_gestures

__all__ = ["register", "exaggerate_file", "order_from_gesture"]

DEFAULT_VOCABULARY = sample_gestures()


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "exaggerate", help="exaggerate a limb group of a BVH clip (paper sections 5-6)",
        description=__doc__.split("\n\n")[2])
    p.add_argument("clip", help="the BVH clip, or a folder of clips (then -o is a folder)")
    p.add_argument("--group", choices=GROUP_NAMES, help="the limb group")
    p.add_argument("--magnitude", type=float, help="B, the maximum of F(t) (1 changes nothing)")
    p.add_argument("--start", type=float, default=0.0, help="start of the window, seconds (default 0)")
    p.add_argument("--duration", type=float, help="length of the window, seconds")
    p.add_argument("--method", choices=METHODS, default="paper",
                   help="paper: the paper's velocity curves (default); smooth: the variant with F = 1 at "
                        "both ends; caf: the Cartoon Animation Filter")
    p.add_argument("--no-ground", action="store_true", help="skip the ground constraint")
    p.add_argument("-o", "--output", required=True, help="the exaggerated clip, BVH (a folder for a folder of clips)")
    p.add_argument("--camera", help="write the automatic camera as JSON here")
    p.add_argument("--distance", type=float,
                   help="camera to the center of view, meters (default: frame the whole character)")
    p.add_argument("--weighted", action="store_true",
                   help="the paper's size-weighted view direction (big links and fast motions count more)")
    p.add_argument("--camera-side", choices=CAMERA_SIDES, default=DEFAULT_CAMERA_SIDE,
                   help="facing: the camera on the side the character faces (default); "
                        "paper: the paper's D = -S/|S| as the sum gives it")
    p.add_argument("--glb", help="write the deformed character as binary glTF here")
    p.add_argument("--expansion", type=float, default=DEFAULT_EXPANSION,
                   help=f"mesh expansion factor F (default {DEFAULT_EXPANSION:g})")
    p.add_argument("--gesture", help="a recorded gesture (CSV): recognized and measured for the order")
    p.add_argument("--model", help="the saved recognizer for --gesture (JSON or NPZ)")
    p.add_argument("--vocabulary", help="folder with vocabulary.json mapping gestures to groups "
                                        "(default: the model's own map, then sample_data/gestures)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    batch = p.add_argument_group("a folder of clips")
    batch.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    batch.add_argument("--scheduler", help="run on a Dask cluster at this address (the dask extra)")
    batch.add_argument("--no-resume", action="store_true",
                       help="redo clips already finished in the output folder (default: skip them)")
    batch.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=_run)


def order_from_gesture(gesture_path, model_path, *, start: float = 0.0, method: str = "paper",
                       vocabulary=None):
    """(ExaggerationOrder, info dict) from a recorded gesture and a saved recognizer."""
    from workbench.capture.io import load_manifest, load_recording, manifest_groups
    from workbench.capture.measure import measure
    from workbench.pipeline.core import make_order
    from workbench.recognition.recognizer import GestureRecognizer

    if model_path is None:
        raise ValueError("--gesture needs --model MODEL.json (a recognizer saved by `workbench train`)")
    recognizer = GestureRecognizer.load(model_path)
    recording = load_recording(gesture_path)
    prediction = recognizer.predict(recording)
    label = prediction.label if prediction.accepted else None
    if label is None:
        raise ValueError(f"{gesture_path}: the gesture was not recognized (closest: {prediction.best_label!r})")
    groups = dict(recognizer.groups or {})
    if label not in groups:
        folder = Path(vocabulary) if vocabulary else DEFAULT_VOCABULARY
        manifest = load_manifest(folder) if folder.exists() else None
        groups.update(manifest_groups(manifest))
    group = label if label in GROUP_NAMES else groups.get(label)
    if group not in GROUP_NAMES:
        raise ValueError(f"{gesture_path}: gesture {label!r} is not mapped to a limb group "
                         f"(give --vocabulary FOLDER with a vocabulary.json, or use --group)")
    measurement = measure(recording)
    order = make_order(group, measurement.magnitude, start, measurement.duration_s, method)
    return order, {"gesture": label, "magnitude": measurement.magnitude,
                   "displacement_m": measurement.displacement_m, "duration_s": measurement.duration_s}


def exaggerate_file(clip, output, order, *, method="paper", ground=True, camera_path=None, glb_path=None,
                    expansion: float = DEFAULT_EXPANSION, camera_distance=None, weighted=False,
                    camera_side=DEFAULT_CAMERA_SIDE):
    """Load ``clip``, run the pipeline, write ``output`` (and the camera, the glb) -> Outcome."""
    from workbench.pipeline.core import export_bvh, export_glb, load_clip, run
    from workbench.storage import atomic_write, check_output

    # Every output is checked before the work starts (no device node, FIFO or folder).
    for path, what in ((output, "BVH file"), (camera_path, "camera file"), (glb_path, "glTF file")):
        if path is not None:
            check_output(path, what=what)
    try:
        outcome = run(load_clip(clip), order, method, ground=ground, camera_distance=camera_distance,
                      weighted=weighted, camera_side=camera_side)
    except ValueError as error:  # a rig or an order that does not suit: say which clip
        message = str(error)
        raise ValueError(message if message.startswith(str(clip)) else f"{clip}: {message}") from None
    export_bvh(outcome.result, outcome.clip, output)
    outcome.summary["output"] = str(output)
    if camera_path is not None:
        atomic_write(camera_path, outcome.camera.to_json() + "\n", what="camera file")
        outcome.summary["camera_file"] = str(camera_path)
    if glb_path is not None:
        export_glb(outcome.result, outcome.clip, glb_path, expansion=expansion, camera=outcome.camera)
        outcome.summary["glb_file"] = str(glb_path)
    return outcome


def _print_text(summary, order, output, outcome) -> None:
    from workbench.pipeline.core import negative_factor_remedy

    stretch = summary["largest_stretch"]
    print(f"{summary['clip']}: {order.group} x{order.magnitude:g} over "
          f"[{order.start:g}, {order.start + order.duration:g}] s ({summary['method']}) -> {output}")
    print(f"  frames changed {summary['frames_changed']}, largest stretch "
          f"{stretch['segment']} x{stretch['ratio']:.2f}, fall-backs {summary['fallbacks']}"
          if stretch else f"  frames changed {summary['frames_changed']}")
    if outcome.negative:
        spans = ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in outcome.negative.spans_seconds)
        remedy = negative_factor_remedy(outcome.method, order.magnitude)
        if outcome.method == "paper":
            remedy = remedy.replace("the smoothed variant", "--method smooth")
        print(f"  warning: F(t) < 0 over {spans} (lowest {outcome.negative.minimum:.2f}): the limb moves "
              f"backwards along its path there; {remedy}")
    if "penetrations_fixed" in summary:
        fixed = summary["penetrations_fixed"]
        print(f"  ground: {fixed['frames_penetrating_before']} frames under the ground before, "
              f"{fixed['frames_corrected']} frames corrected")
    if outcome.camera is not None:
        print(f"  camera at {[round(float(x), 3) for x in outcome.camera.position]} looking at "
              f"{[round(float(x), 3) for x in outcome.camera.target]} ({outcome.camera.how})")


def _run_batch(args, order, info) -> int:
    import sys

    from workbench.pipeline.batch import BatchJob, run_batch, summary_table

    unsupported = [flag for flag, value in (("--camera", args.camera), ("--glb", args.glb)) if value]
    if unsupported:
        raise ValueError(f"{', '.join(unsupported)}: with a folder of clips every clip's camera goes to "
                         f"OUT/<clip>.camera.json; glTF export is for one clip")
    job = BatchJob(order.group, order.magnitude, order.start, order.duration, method=args.method,
                   ground=not args.no_ground, camera_distance=args.distance, weighted=args.weighted,
                   camera_side=args.camera_side)
    rows = run_batch(job, args.clip, args.output, jobs=args.jobs, scheduler=args.scheduler,
                     resume=not args.no_resume, progress=None if (args.quiet or args.json) else sys.stderr)
    if args.json:
        print(json.dumps({"clips": rows, **({"from_gesture": info} if info else {})}, default=float))
    else:
        print(summary_table(rows))
    return 1 if any(row["status"] == "failed" for row in rows) else 0


def _run(args) -> int:
    from workbench.pipeline.core import make_order

    info = {}
    if args.gesture:
        if args.group or args.magnitude is not None or args.duration is not None:
            raise ValueError("--gesture takes the group, magnitude and duration from the gesture; "
                             "leave out --group, --magnitude and --duration")
        order, info = order_from_gesture(args.gesture, args.model, start=args.start, method=args.method,
                                         vocabulary=args.vocabulary)
    else:
        missing = [f"--{name}" for name in ("group", "magnitude", "duration") if getattr(args, name) is None]
        if missing:
            raise ValueError(f"give {', '.join(missing)} (or --gesture REC.csv --model MODEL.json)")
        order = make_order(args.group, args.magnitude, args.start, args.duration, args.method)
    if args.expansion <= 0:
        raise ValueError(f"--expansion must be positive, got {args.expansion}")
    if args.distance is not None and not args.distance > 0:
        raise ValueError(f"--distance must be positive (meters), got {args.distance}")
    if Path(args.clip).is_dir():
        return _run_batch(args, order, info)
    outcome = exaggerate_file(args.clip, args.output, order, method=args.method, ground=not args.no_ground,
                              camera_path=args.camera, glb_path=args.glb, expansion=args.expansion,
                              camera_distance=args.distance, weighted=args.weighted,
                              camera_side=args.camera_side)
    summary = {**outcome.summary, **({"from_gesture": info} if info else {})}
    if args.json:
        # No NaN or Infinity in the output: a value that overflowed is an error, not JSON.
        print(json.dumps(summary, default=float, allow_nan=False))
    else:
        _print_text(summary, order, args.output, outcome)
    return 0
