"""Gesture recordings on disk, and folders of them as a gesture vocabulary.

File format (``.csv``, UTF-8, ``\\n`` line ends)
-----------------------------------------------
Line 1 is a comment holding one JSON object, the header::

    # workbench-recording {"calibration": {...}, "device": "...", "format": 1, "label": "circle",
    #                      "metadata": {...}, "rate": 100.0, "source": "simulated"}

(on one line). Keys: ``format`` (1), ``label`` (string or null), ``source``, ``device``,
``calibration`` (``{"zero": [x, y, z], "one_g": [x, y, z], "origin": ...}`` in raw
counts, or null), ``rate`` (nominal samples per second) and ``metadata`` (any JSON
object). Line 2 names the columns, then one sample per line::

    t,ax,ay,az,buttons
    0.000000,0.0095,-0.0185,1.0000,0
    0.010000,0.0190,-0.0185,0.9804,4

``t`` seconds (strictly increasing), ``ax ay az`` acceleration in g in the device's
frame (gravity included), ``buttons`` the 16-bit button mask (see
``workbench.capture.recording``; bit ``0x0004`` is B). Columns may come in any
order; ``buttons`` may be left out (zeros); other columns are ignored. The JSON
header may be left out too, for hand-made files: then the label is unknown and the
rate is taken from the median time step. Further lines starting with ``#`` are
comments. Numbers are written with fixed precision (t to 1 us, acceleration to
1e-4 g) so that writing the same recording twice gives the same bytes.

A vocabulary is a folder of such files (subfolders included). Each file's label is
its header label, else the name of the subfolder it sits in. A ``vocabulary.json``
beside them (as in ``sample_data/gestures``) may map each gesture to a limb group
and split the files into ``train`` and ``test``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.capture.recording import Recording

FORMAT_VERSION = 1
HEADER_PREFIX = "# workbench-recording "
COLUMNS = ("t", "ax", "ay", "az", "buttons")
REQUIRED_COLUMNS = ("t", "ax", "ay", "az")
# The recogniser resamples every gesture with a cubic spline and the measurement
# needs a few rest frames: below this many samples a file cannot be a gesture.
MIN_SAMPLES = 10
MANIFEST_NAME = "vocabulary.json"


class RecordingFormatError(ValueError):
    """A recording file that cannot be read; the message names the file and line."""

    def __init__(self, path, line: int | None, message: str):
        self.path = Path(path)
        self.line = line
        self.reason = message
        where = f"{self.path}" if line is None else f"{self.path}, line {line}"
        super().__init__(f"{where}: {message}")


# ---------------------------------------------------------------------------
# Writing


def _header(recording: Recording) -> dict:
    return {
        "format": FORMAT_VERSION,
        "label": recording.label,
        "source": recording.source,
        "device": recording.device,
        "calibration": recording.calibration,
        "rate": float(recording.rate),
        "metadata": recording.metadata,
    }


def format_recording(recording: Recording) -> str:
    """The file text of ``recording`` (what ``save_recording`` writes)."""
    header = json.dumps(_header(recording), sort_keys=True, separators=(", ", ": "),
                        allow_nan=False)
    columns = np.column_stack([recording.t, recording.accel])
    rows = [f"{t:.6f},{ax:.4f},{ay:.4f},{az:.4f},{int(b)}"
            for (t, ax, ay, az), b in zip(columns.tolist(), recording.buttons.tolist())]
    return "\n".join([HEADER_PREFIX + header, ",".join(COLUMNS), *rows]) + "\n"


def save_recording(recording: Recording, path) -> Path:
    """Write ``recording`` to ``path`` atomically.

    The text goes to a temporary file in the same folder, which then replaces
    ``path`` in one step (``os.replace``): a crash or a full disk never leaves half
    a recording behind. Returns the path.
    """
    path = Path(path)
    if not np.all(np.isfinite(recording.accel)) or not np.all(np.isfinite(recording.t)):
        raise ValueError(f"{path}: refusing to save a recording with non-finite values")
    if recording.n_samples > 1 and np.any(np.diff(np.round(recording.t, 6)) <= 0):
        raise ValueError(f"{path}: sample times must increase by at least 1 us to be saved")
    text = format_recording(recording)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline="\n") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


# ---------------------------------------------------------------------------
# Reading


def _parse_header(path: Path, text: str) -> dict:
    try:
        header = json.loads(text)
    except json.JSONDecodeError as error:
        raise RecordingFormatError(path, 1, f"header is not valid JSON ({error.msg})") from None
    if not isinstance(header, dict):
        raise RecordingFormatError(path, 1, "header must be a JSON object")
    version = header.get("format", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise RecordingFormatError(path, 1, f"unknown format version {version!r} "
                                            f"(this workbench reads {FORMAT_VERSION})")
    rate = header.get("rate")
    if rate is not None and (not isinstance(rate, (int, float)) or not math.isfinite(rate)
                             or rate <= 0):
        raise RecordingFormatError(path, 1, f"header field 'rate' must be a positive number, "
                                            f"got {rate!r}")
    calibration = header.get("calibration")
    if calibration is not None:
        if not isinstance(calibration, dict) or any(
                not isinstance(calibration.get(key), list) or len(calibration[key]) != 3
                for key in ("zero", "one_g")):
            raise RecordingFormatError(path, 1, "header field 'calibration' must hold 'zero' "
                                                "and 'one_g' lists of 3 numbers")
    for key in ("label", "source", "device"):
        if header.get(key) is not None and not isinstance(header[key], str):
            raise RecordingFormatError(path, 1, f"header field {key!r} must be a string")
    if not isinstance(header.get("metadata", {}), dict):
        raise RecordingFormatError(path, 1, "header field 'metadata' must be a JSON object")
    return header


def parse_recording(text: str, path="<string>") -> Recording:
    """Parse the text of a recording file; errors name ``path`` and the line."""
    path = Path(path)
    lines = text.splitlines()
    header: dict = {}
    index = 0
    if lines and lines[0].startswith(HEADER_PREFIX):
        header = _parse_header(path, lines[0][len(HEADER_PREFIX):])
        index = 1
    # Skip comments and blank lines up to the column names.
    while index < len(lines) and (not lines[index].strip() or lines[index].lstrip().startswith("#")):
        index += 1
    if index >= len(lines):
        raise RecordingFormatError(path, None, "no column names: expected a line "
                                               f"'{','.join(COLUMNS)}'")
    names = [name.strip() for name in lines[index].split(",")]
    missing = [name for name in REQUIRED_COLUMNS if name not in names]
    if missing:
        raise RecordingFormatError(path, index + 1, f"missing column(s) {', '.join(missing)} "
                                                    f"(found {', '.join(names)}; "
                                                    f"need {','.join(COLUMNS)})")
    duplicated = sorted({name for name in names if names.count(name) > 1})
    if duplicated:
        raise RecordingFormatError(path, index + 1, f"column(s) named twice: "
                                                    f"{', '.join(duplicated)}")
    wanted = [names.index(name) for name in REQUIRED_COLUMNS]
    button_column = names.index("buttons") if "buttons" in names else None

    values, buttons, line_numbers = [], [], []
    for number, line in enumerate(lines[index + 1:], start=index + 2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        fields = line.split(",")
        if len(fields) != len(names):
            raise RecordingFormatError(path, number, f"expected {len(names)} fields "
                                                     f"({','.join(names)}), found {len(fields)}")
        row = []
        for column in wanted:
            field = fields[column].strip()
            try:
                value = float(field)
            except ValueError:
                raise RecordingFormatError(path, number, f"column {names[column]!r}: "
                                                         f"{field!r} is not a number") from None
            if not math.isfinite(value):
                raise RecordingFormatError(path, number, f"column {names[column]!r}: "
                                                         f"{field!r} is not finite")
            row.append(value)
        if button_column is not None:
            field = fields[button_column].strip()
            try:
                mask = int(field)
            except ValueError:
                raise RecordingFormatError(path, number, f"column 'buttons': {field!r} is not "
                                                         "a whole number") from None
            if not 0 <= mask <= 0xFFFF:
                raise RecordingFormatError(path, number, f"column 'buttons': {mask} is not a "
                                                         "16-bit button mask")
            buttons.append(mask)
        if line_numbers and row[0] <= values[-1][0]:
            raise RecordingFormatError(path, number, f"time {row[0]:g} s does not increase "
                                                     f"(previous sample: {values[-1][0]:g} s, "
                                                     f"line {line_numbers[-1]})")
        values.append(row)
        line_numbers.append(number)

    if len(values) < MIN_SAMPLES:
        raise RecordingFormatError(path, None, f"{len(values)} samples; a gesture needs at "
                                               f"least {MIN_SAMPLES}")
    data = np.asarray(values, dtype=np.float64)
    rate = header.get("rate")
    if rate is None:
        rate = 1.0 / float(np.median(np.diff(data[:, 0])))
    return Recording(
        t=data[:, 0], accel=data[:, 1:4],
        buttons=np.asarray(buttons, dtype=np.int64) if buttons else None,
        label=header.get("label"), source=header.get("source") or "unknown",
        device=header.get("device") or "", calibration=header.get("calibration"),
        rate=float(rate), metadata=dict(header.get("metadata") or {}))


def load_recording(path) -> Recording:
    """Read one recording file (see the module docstring for the format).

    Raises
    ------
    RecordingFormatError
        (a ValueError) naming the file and line: missing columns, a value that is
        not a number or not finite, time not increasing, fewer than MIN_SAMPLES
        samples, a bad header.
    OSError
        When the file cannot be read.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")   # a spreadsheet's byte-order mark is fine
    except UnicodeDecodeError as error:
        raise RecordingFormatError(path, None, f"not a UTF-8 text file ({error.reason})") from None
    return parse_recording(text, path)


# ---------------------------------------------------------------------------
# Vocabularies


@dataclass(frozen=True)
class FileProblem:
    """A file that could not be loaded as part of a vocabulary."""

    path: Path
    message: str


class Vocabulary(dict):
    """``label -> list of Recording`` (a plain dict), plus what was learnt on the way.

    Attributes
    ----------
    folder : Path
    files : dict, label -> list of Path, in the same order as the recordings
    groups : dict, label -> limb group name, from ``vocabulary.json`` (empty without one)
    problems : list of FileProblem, the files skipped with ``errors="report"``
    """

    def __init__(self, folder, items=(), *, files=None, groups=None, problems=None):
        super().__init__(items)
        self.folder = Path(folder)
        self.files = dict(files or {})
        self.groups = dict(groups or {})
        self.problems = list(problems or [])


def load_manifest(folder) -> dict | None:
    """The folder's ``vocabulary.json`` as a dict, or None when there is none."""
    path = Path(folder) / MANIFEST_NAME
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise RecordingFormatError(path, error.lineno, f"not valid JSON ({error.msg})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("gestures"), dict):
        raise RecordingFormatError(path, None, "expected an object with a 'gestures' object")
    return manifest


def load_vocabulary(folder, *, split: str | None = None, errors: str = "raise") -> Vocabulary:
    """Load every recording in ``folder`` as ``{label: [Recording, ...]}``.

    Parameters
    ----------
    folder : path
        A folder of recording files (``*.csv``, subfolders included).
    split : None, "train" or "test"
        With a ``vocabulary.json``, keep only the files it lists under that split.
    errors : "raise" or "report"
        ``"raise"`` (the default) stops at the first bad file with its
        RecordingFormatError. ``"report"`` loads the good files and lists the bad
        ones, with their messages, in ``result.problems``: nothing is silently lost.

    Returns
    -------
    Vocabulary
        A dict label -> recordings (sorted by file name), with ``files``,
        ``groups`` and ``problems`` attributes.
    """
    if errors not in ("raise", "report"):
        raise ValueError(f"errors must be 'raise' or 'report', got {errors!r}")
    if split not in (None, "train", "test"):
        raise ValueError(f"split must be None, 'train' or 'test', got {split!r}")
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such vocabulary folder")
    manifest = load_manifest(folder)
    groups = {}
    if manifest is not None:
        groups = {label: entry.get("group") for label, entry in manifest["gestures"].items()
                  if isinstance(entry, dict) and entry.get("group")}
    if split is not None:
        if manifest is None:
            raise ValueError(f"{folder}: split={split!r} needs a {MANIFEST_NAME}")
        paths = sorted(folder / name for entry in manifest["gestures"].values()
                       for name in entry.get(split, []))
    else:
        paths = sorted(folder.rglob("*.csv"))
    recordings: dict = {}
    files: dict = {}
    problems = []
    for path in paths:
        try:
            recording = load_recording(path)
            label = recording.label
            if label is None:
                if path.parent == folder:
                    raise RecordingFormatError(path, 1, "no label: give one in the header or put "
                                                        "the file in a folder named after it")
                label = path.parent.name
                recording = recording.with_label(label)
        except (RecordingFormatError, OSError) as error:
            if errors == "raise":
                raise
            problems.append(FileProblem(path, str(error)))
            continue
        recordings.setdefault(label, []).append(recording)
        files.setdefault(label, []).append(path)
    if not recordings and errors == "raise":
        raise ValueError(f"{folder}: no recordings (*.csv) found")
    return Vocabulary(folder, recordings, files=files, groups=groups, problems=problems)
