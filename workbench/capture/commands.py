"""``workbench record`` and ``workbench measure``: capture a gesture, size it up.

    workbench record --source wiimote [PATH] --label NAME [-o FILE [--force]]
    workbench record --source joycon [PATH] --label NAME -o FILE
    workbench record --source phone [ADDRESS[:PORT]] --label NAME [-o FILE]
    workbench record --source replay FILE --label NAME -o FILE
    workbench record --source simulated GESTURE [--seed N --speed S --size S --tilt DEG] -o FILE
    workbench measure FILE [--json]
"""

from __future__ import annotations

import json
import sys

SOURCES = ("wiimote", "joycon", "phone", "replay", "simulated")
LIVE_SOURCES = ("wiimote", "joycon", "phone")


def register(subparsers) -> None:
    record = subparsers.add_parser(
        "record", help="record one gesture to a file (Wii Remote, replay or simulated remote)",
        description=(
            "Record one gesture. With a Wii Remote, hold B while moving and release it to end; "
            "the samples just before and after are kept as the remote's rest. 'phone' serves a "
            "page on the local network (its address is printed, with a QR code): open it on the "
            "phone and hold its button while moving. 'replay FILE' "
            "plays a recording again, 'simulated GESTURE' runs the simulated remote through "
            "the same driver."),
    )
    record.add_argument("--source", nargs="+", required=True, metavar=("KIND", "ARG"),
                        help="wiimote [HIDRAW_PATH] | joycon [HIDRAW_PATH] | phone [ADDRESS[:PORT]] | "
                             "replay FILE | simulated GESTURE")
    record.add_argument("--label", help="the gesture's name (default: the source's)")
    record.add_argument("-o", "--output",
                        help="recording file to write (.csv); default: a new file in the "
                             "recordings folder the workbench app reads ($WORKBENCH_RECORDINGS "
                             "or the user's data folder), named after the label")
    record.add_argument("--force", action="store_true",
                        help="replace the output file if it exists (default: refuse)")
    record.add_argument("--seed", type=int, default=0, help="simulated: the performance's seed")
    record.add_argument("--speed", type=float, default=1.0, help="simulated: speed factor")
    record.add_argument("--size", type=float, default=1.0, help="simulated: size factor")
    record.add_argument("--tilt", type=float, default=0.0, metavar="DEG",
                        help="simulated: roll of the remote in degrees")
    record.add_argument("--realtime", action="store_true",
                        help="replay/simulated: run at the real rate instead of at once")
    record.add_argument("--timeout", type=float, default=120.0, metavar="S",
                        help="wiimote, joycon, phone: give up when no complete order came in S seconds")
    record.set_defaults(handler=_record)

    measure = subparsers.add_parser(
        "measure", help="magnitude, displacement and duration of a recorded gesture",
        description=(
            "Double-integrate the acceleration between B's press and release (gravity from "
            "the rest around it, zero velocity at both ends) and map the size to the "
            "exaggeration magnitude (paper section 4.2)."),
    )
    measure.add_argument("file", help="a recording file")
    measure.add_argument("--json", action="store_true", help="print one JSON object")
    measure.set_defaults(handler=_measure)


def _make_source(args):
    from workbench.capture import sources

    kind, extra = args.source[0], args.source[1:]
    if kind not in SOURCES:
        raise ValueError(f"--source must be one of {', '.join(SOURCES)}, got {kind!r}")
    if kind in ("wiimote", "joycon"):
        if len(extra) > 1:
            raise ValueError(f"--source {kind} takes at most one hidraw path")
        source = sources.WiimoteSource if kind == "wiimote" else sources.JoyConSource
        return source(extra[0] if extra else None, label=args.label)
    if kind == "phone":
        if len(extra) > 1:
            raise ValueError("--source phone takes at most one ADDRESS[:PORT] to listen on")
        host, port = _address(extra[0]) if extra else (None, 0)
        return sources.PhoneSource(host=host, port=port, label=args.label)
    if len(extra) != 1:
        what = "FILE" if kind == "replay" else "GESTURE"
        raise ValueError(f"--source {kind} needs one {what}")
    if kind == "replay":
        return sources.ReplaySource(extra[0], realtime=args.realtime, label=args.label)
    from workbench.capture.simulated import GESTURES

    if extra[0] not in GESTURES:
        raise ValueError(f"unknown gesture {extra[0]!r}; known: {', '.join(GESTURES)}")
    return sources.SimulatedSource(extra[0], seed=args.seed, speed=args.speed, size=args.size,
                                   tilt_deg=args.tilt, realtime=args.realtime, label=args.label)


def _address(text: str) -> tuple[str, int]:
    """``ADDRESS[:PORT]`` -> (address, port); the address must be an IP address."""
    import ipaddress

    host, _, port = text.rpartition(":") if text.count(":") == 1 else (text, "", "0")
    try:
        ipaddress.ip_address(host)
        number = int(port)
    except ValueError:
        raise ValueError(f"--source phone: {text!r} is not ADDRESS[:PORT] "
                         "(an IP address of this computer, a port number)") from None
    if not 0 <= number <= 65535:
        raise ValueError(f"--source phone: port {number} is not 0 to 65535")
    return host, number


def _announce_phone(source) -> None:
    """Start the phone source's server and say where the phone should go (with a QR code)."""
    import segno

    from workbench.capture.phone import HOLDING

    url = source.open()
    print(f"Open this address on the phone (same network): {url}", file=sys.stderr)
    segno.make(url, error="m").terminal(out=sys.stderr, compact=True)
    print(f"Accept the page's certificate, hold the phone {HOLDING},\n"
          "then hold the button on the page while you move; let go to end.", file=sys.stderr,
          flush=True)


def _record(args) -> int:
    from workbench.capture.io import save_recording
    from workbench.capture.wiimote import RemoteDisconnected

    from workbench import storage

    # Everything that can be refused is refused before the capture starts.
    if args.label is not None:
        storage.check_label(args.label, "--label")
    if args.output is not None:
        storage.check_output(args.output, overwrite=args.force, what="recording")
    source = _make_source(args)
    live = args.source[0] in LIVE_SOURCES
    if args.output is None:
        # The app's recordings folder, under the app's file names (never replacing one).
        label = args.label or getattr(source, "label", None) or getattr(
            getattr(source, "recording", None), "label", None)
        if not label:
            raise ValueError("give --label (the file is named after it) or -o FILE")
        folder = storage.default_recordings_dir()
        args.output = storage.new_recording_path(folder, label)
        storage.check_output(args.output, overwrite=False, what="recording")
    try:
        if args.source[0] == "phone":
            _announce_phone(source)
        phone_words = ("Button held on the phone: recording...", "Released: done.")
        source.start((_progress(*phone_words) if args.source[0] == "phone" else _progress())
                     if live else None)
        if live and args.source[0] != "phone":
            print(f"{source.controller.name} ready: hold B while you move, release it to end.",
                  file=sys.stderr)
        recording = source.wait(timeout=args.timeout if live else None)
    except RemoteDisconnected as error:
        if error.recording is None:
            raise
        save_recording(error.recording, args.output, overwrite=args.force)
        raise RemoteDisconnected(f"{error}; the {error.recording.n_samples} samples recorded "
                                 f"before it were saved to {args.output}",
                                 error.recording) from None
    path = save_recording(recording, args.output, overwrite=args.force)
    first, stop = recording.press_window()
    origin = (recording.calibration or {}).get("origin", "none")
    print(f"wrote {path}: {recording.n_samples} samples ({recording.duration:.2f} s, "
          f"B held over {stop - first}), label {recording.label!r}, source {recording.source}, "
          f"calibration {origin}")
    return 0


def _progress(pressed: str = "B down: recording...", released: str = "B up: done."):
    """An on_sample callback telling the user when B (or the phone page's button) went down and up."""
    from workbench.capture.recording import BUTTON_B

    held = [False]

    def on_sample(sample):
        now = bool(sample.buttons & BUTTON_B)
        if now != held[0]:
            held[0] = now
            print(pressed if now else released, file=sys.stderr, flush=True)

    return on_sample


def _measure(args) -> int:
    from workbench.capture.io import load_recording
    from workbench.capture.measure import measure

    recording = load_recording(args.file)
    result = measure(recording)
    if args.json:
        print(json.dumps({"file": str(args.file), "label": recording.label, **result.to_json()},
                         sort_keys=True))
        return 0
    first, stop = result.window
    print(f"{args.file}: {recording.label or 'no label'}")
    print(f"  magnitude     {result.magnitude:.2f}")
    print(f"  displacement  {result.displacement_m:.3f} m (path {result.path_length_m:.3f} m)")
    print(f"  duration      {result.duration_s:.2f} s ({result.n_samples} samples at "
          f"{recording.rate:g} Hz, samples {first}..{stop - 1})")
    return 0
