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

Limits (``docs/limits.md``): a file of at most MAX_FILE_BYTES, a header line of at
most MAX_HEADER_CHARS nested at most ``storage.MAX_JSON_DEPTH`` deep, at most
MAX_COLUMNS columns, MIN_SAMPLES to MAX_SAMPLES samples over at most
MAX_DURATION_S seconds, accelerations within MAX_ACCEL_G, a header rate within a
factor RATE_TOLERANCE of the rate the sample times show. Labels follow
``workbench.storage.check_label``.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench import storage
from workbench.capture.recording import Recording

FORMAT_VERSION = 1
HEADER_PREFIX = "# workbench-recording "
COLUMNS = ("t", "ax", "ay", "az", "buttons")
REQUIRED_COLUMNS = ("t", "ax", "ay", "az")
# The recogniser resamples every gesture with a cubic spline and the measurement
# needs a few rest frames: below this many samples a file cannot be a gesture.
MIN_SAMPLES = 10
# A gesture is a movement of a few seconds; a minute bounds the longest one
# anybody performs, with room for the rest around it.
MAX_DURATION_S = 60.0
# 60 s at 500 samples per second (the fastest controllers send 200).
MAX_SAMPLES = 30_000
# MAX_SAMPLES lines of t and three accelerations with room for extra columns.
MAX_FILE_BYTES = 8 * 1024 * 1024
MAX_HEADER_CHARS = 64 * 1024
MAX_COLUMNS = 64
# Hand-held accelerometers measure up to about 16 g; anything far beyond is not a gesture.
MAX_ACCEL_G = 64.0
# The header's nominal rate must agree with the sample times this closely.
RATE_TOLERANCE = 2.0
MANIFEST_NAME = "vocabulary.json"
MAX_MANIFEST_BYTES = 1024 * 1024
SPLITS = ("train", "test")


class RecordingFormatError(ValueError):
    """A recording file that cannot be read; the message names the file and line."""

    def __init__(self, path, line: int | None, message: str):
        self.path = Path(path)
        self.line = line
        self.reason = message
        where = f"{self.path}" if line is None else f"{self.path}, line {line}"
        super().__init__(f"{where}: {message}")


def check_recording(recording: Recording, path="<recording>") -> Recording:
    """The limits every recording meets, whether read or about to be written:
    finite values, times increasing, at least MIN_SAMPLES and at most
    MAX_SAMPLES samples over at most MAX_DURATION_S seconds, accelerations
    within MAX_ACCEL_G, a valid label. Raises RecordingFormatError."""
    n = recording.n_samples
    if n < MIN_SAMPLES:
        raise RecordingFormatError(path, None, f"{n} samples; a gesture needs at least "
                                               f"{MIN_SAMPLES}")
    if n > MAX_SAMPLES:
        raise RecordingFormatError(path, None, f"more than {MAX_SAMPLES} samples; a gesture "
                                               f"recording holds at most {MAX_SAMPLES}")
    if not np.all(np.isfinite(recording.accel)) or not np.all(np.isfinite(recording.t)):
        raise RecordingFormatError(path, None, "non-finite values")
    if np.any(np.abs(recording.accel) > MAX_ACCEL_G):
        raise RecordingFormatError(path, None, f"accelerations beyond {MAX_ACCEL_G:g} g: "
                                               "not a hand-held accelerometer")
    with np.errstate(over="ignore", invalid="ignore"):
        duration = float(recording.t[-1]) - float(recording.t[0])
    if not duration <= MAX_DURATION_S:
        shown = f"{duration:.1f} s" if math.isfinite(duration) else "an overflowing time span"
        raise RecordingFormatError(path, None, f"the recording lasts {shown}; a gesture "
                                               f"recording is at most {MAX_DURATION_S:g} s long")
    if recording.label is not None:
        try:
            storage.check_label(recording.label)
        except storage.LabelError as error:
            raise RecordingFormatError(path, None, str(error)) from None
    return recording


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
    import json

    header = json.dumps(_header(recording), sort_keys=True, separators=(", ", ": "),
                        allow_nan=False)
    columns = np.column_stack([recording.t, recording.accel])
    rows = [f"{t:.6f},{ax:.4f},{ay:.4f},{az:.4f},{int(b)}"
            for (t, ax, ay, az), b in zip(columns.tolist(), recording.buttons.tolist())]
    return "\n".join([HEADER_PREFIX + header, ",".join(COLUMNS), *rows]) + "\n"


def save_recording(recording: Recording, path, *, overwrite: bool = True) -> Path:
    """Write ``recording`` to ``path`` atomically (``workbench.storage.atomic_write``:
    a crash or a full disk never leaves half a recording behind, and never
    destroys the file it replaces). ``overwrite=False`` refuses an existing file.
    The recording must meet ``check_recording``'s limits, so that every file
    written can be read back. Returns the path.
    """
    path = Path(path)
    storage.check_output(path, overwrite=overwrite, what="recording")
    try:
        check_recording(recording, path)
    except RecordingFormatError as error:
        raise ValueError(f"{path}: refusing to save: {error.reason}") from None
    if recording.n_samples > 1 and np.any(np.diff(np.round(recording.t, 6)) <= 0):
        raise ValueError(f"{path}: sample times must increase by at least 1 us to be saved")
    text = format_recording(recording)
    if len(text.splitlines()[0]) > MAX_HEADER_CHARS + len(HEADER_PREFIX):
        raise ValueError(f"{path}: refusing to save: the header (metadata) is longer than "
                         f"{MAX_HEADER_CHARS} characters")
    return storage.atomic_write(path, text, overwrite=overwrite, what="recording")


def relabel_recording(path, label: str, folder=None) -> tuple[Recording, Path]:
    """Give the recording file ``path`` (a file of ``folder``, default its own
    folder) the label ``label``: its header says the new label and its name
    starts with it (``storage.new_recording_path``: the same time stamp, an
    index that names no other file). The new file is written in full before
    the old one is removed (``storage.replace_file``). Returns the relabelled
    recording, as read from the file, and its new path.
    """
    path = Path(path)
    folder = Path(folder) if folder is not None else path.parent
    storage.check_label(label, "new label")
    storage.owned_file(folder, path)
    recording = load_recording(path).with_label(label)
    old_label, stamp, index = _name_parts(path)
    if old_label == label:
        new_path = path
    else:
        new_path = storage.new_recording_path(folder, label, index, stamp=stamp)
    text = format_recording(recording)
    return recording, storage.replace_file(folder, path, new_path, text)


def delete_recording(path, folder=None) -> Path:
    """Delete the recording file ``path``, a file of ``folder`` (default its own
    folder; ``storage.remove_file`` refuses anything else). Returns the path."""
    path = Path(path)
    return storage.remove_file(path.parent if folder is None else folder, path)


def _name_parts(path: Path) -> tuple[str | None, str | None, int]:
    """``(label, stamp, index)`` of a ``<label>-<YYYYmmdd>-<HHMMSS>-<index>.csv``
    name (``storage.recording_file_name``); ``(None, None, 0)`` for another name."""
    parts = path.stem.rsplit("-", 3)
    if len(parts) == 4 and parts[1].isdigit() and parts[2].isdigit() and parts[3].isdigit():
        return parts[0], f"{parts[1]}-{parts[2]}", int(parts[3])
    return None, None, 0


# ---------------------------------------------------------------------------
# Reading


def _is_number(value) -> bool:
    # JSON booleans are Python bools, which are ints: they are not numbers here.
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def _parse_header(path: Path, text: str) -> dict:
    if len(text) > MAX_HEADER_CHARS:
        raise RecordingFormatError(path, 1, f"header longer than {MAX_HEADER_CHARS} characters")
    try:
        header = storage.load_json_text(text)
    except ValueError as error:
        reason = getattr(error, "msg", None) or str(error)
        raise RecordingFormatError(path, 1, f"header is not valid JSON ({reason})") from None
    if not isinstance(header, dict):
        raise RecordingFormatError(path, 1, "header must be a JSON object")
    version = header.get("format", FORMAT_VERSION)
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise RecordingFormatError(path, 1, f"unknown format version {storage.excerpt(version)} "
                                            f"(this workbench reads {FORMAT_VERSION})")
    rate = header.get("rate")
    if rate is not None and not (_is_number(rate) and rate > 0):
        raise RecordingFormatError(path, 1, f"header field 'rate' must be a positive number, "
                                            f"got {storage.excerpt(rate)}")
    calibration = header.get("calibration")
    if calibration is not None:
        if not isinstance(calibration, dict) or any(
                not isinstance(calibration.get(key), list) or len(calibration[key]) != 3
                or not all(_is_number(v) for v in calibration[key])
                for key in ("zero", "one_g")):
            raise RecordingFormatError(path, 1, "header field 'calibration' must hold 'zero' "
                                                "and 'one_g' lists of 3 numbers")
    for key in ("label", "source", "device"):
        if header.get(key) is not None and not isinstance(header[key], str):
            raise RecordingFormatError(path, 1, f"header field {key!r} must be a string")
    if header.get("label") is not None:
        try:
            storage.check_label(header["label"])
        except storage.LabelError as error:
            raise RecordingFormatError(path, 1, f"header field 'label': {error}") from None
    if not isinstance(header.get("metadata", {}), dict):
        raise RecordingFormatError(path, 1, "header field 'metadata' must be a JSON object")
    return header


def _column_names(path: Path, line: str, number: int) -> list[str]:
    names = [name.strip() for name in line.split(",", MAX_COLUMNS)]
    if len(names) > MAX_COLUMNS:
        raise RecordingFormatError(path, number, f"more than {MAX_COLUMNS} columns")
    shown = storage.excerpt(",".join(names), 80)
    missing = [name for name in REQUIRED_COLUMNS if name not in names]
    if missing:
        raise RecordingFormatError(path, number, f"missing column(s) {', '.join(missing)} "
                                                 f"(found {shown}; need {','.join(COLUMNS)})")
    duplicated = sorted(name for name, count in Counter(names).items() if count > 1)
    if duplicated:
        raise RecordingFormatError(path, number, "column(s) named twice: "
                                                 + storage.excerpt(", ".join(duplicated), 80))
    return names


def parse_recording(text: str, path="<string>") -> Recording:
    """Parse the text of a recording file; errors name ``path`` and the line."""
    path = Path(path)
    if len(text) > MAX_FILE_BYTES:
        raise RecordingFormatError(path, None, f"longer than {MAX_FILE_BYTES} characters; "
                                               "a gesture recording is smaller")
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
    names = _column_names(path, lines[index], index + 1)
    wanted = [names.index(name) for name in REQUIRED_COLUMNS]
    button_column = names.index("buttons") if "buttons" in names else None

    values, buttons, line_numbers = [], [], []
    for number, line in enumerate(lines[index + 1:], start=index + 2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if len(values) >= MAX_SAMPLES:
            raise RecordingFormatError(path, number, f"more than {MAX_SAMPLES} samples; a "
                                                     f"gesture recording holds at most "
                                                     f"{MAX_SAMPLES}")
        fields = line.split(",", len(names))
        if len(fields) != len(names):
            found = f"more than {len(names)}" if len(fields) > len(names) else str(len(fields))
            raise RecordingFormatError(path, number, f"expected {len(names)} fields "
                                                     f"({storage.excerpt(','.join(names), 80)}), "
                                                     f"found {found}")
        row = []
        for column in wanted:
            field = fields[column].strip()
            try:
                value = float(field)
            except ValueError:
                raise RecordingFormatError(path, number, f"column {names[column]!r}: "
                                                         f"{storage.excerpt(field)} is not a "
                                                         "number") from None
            if not math.isfinite(value):
                raise RecordingFormatError(path, number, f"column {names[column]!r}: "
                                                         f"{storage.excerpt(field)} is not finite")
            if column != wanted[0] and abs(value) > MAX_ACCEL_G:
                raise RecordingFormatError(path, number, f"column {names[column]!r}: {value:g} g "
                                                         f"is beyond {MAX_ACCEL_G:g} g")
            row.append(value)
        if button_column is not None:
            field = fields[button_column].strip()
            mask = int(field) if field.isdigit() and len(field) <= 5 else None
            if mask is None or not 0 <= mask <= 0xFFFF:
                raise RecordingFormatError(path, number, f"column 'buttons': "
                                                         f"{storage.excerpt(field)} is not a whole "
                                                         "number from 0 to 65535 (a 16-bit "
                                                         "button mask)")
            buttons.append(mask)
        if line_numbers:
            if row[0] <= values[-1][0]:
                raise RecordingFormatError(path, number, f"time {row[0]:g} s does not increase "
                                                         f"(previous sample: {values[-1][0]:g} s, "
                                                         f"line {line_numbers[-1]})")
            if row[0] - values[0][0] > MAX_DURATION_S:
                raise RecordingFormatError(path, number, f"time {row[0]:g} s is more than "
                                                         f"{MAX_DURATION_S:g} s after the first "
                                                         "sample; a gesture recording is at most "
                                                         f"{MAX_DURATION_S:g} s long")
        values.append(row)
        line_numbers.append(number)

    if len(values) < MIN_SAMPLES:
        raise RecordingFormatError(path, None, f"{len(values)} samples; a gesture needs at "
                                               f"least {MIN_SAMPLES}")
    data = np.asarray(values, dtype=np.float64)
    measured = 1.0 / float(np.median(np.diff(data[:, 0])))
    rate = header.get("rate")
    if rate is None:
        rate = measured
    elif not (1.0 / RATE_TOLERANCE <= rate / measured <= RATE_TOLERANCE):
        raise RecordingFormatError(path, 1, f"header field 'rate' is {rate:g} Hz but the sample "
                                            f"times show {measured:g} Hz")
    if not math.isfinite(rate):
        raise RecordingFormatError(path, None, "the sample times give no finite rate")
    recording = Recording(
        t=data[:, 0], accel=data[:, 1:4],
        buttons=np.asarray(buttons, dtype=np.int64) if buttons else None,
        label=header.get("label"), source=header.get("source") or "unknown",
        device=header.get("device") or "", calibration=header.get("calibration"),
        rate=float(rate), metadata=dict(header.get("metadata") or {}))
    return check_recording(recording, path)


def load_recording(path) -> Recording:
    """Read one recording file (see the module docstring for the format).

    Raises
    ------
    RecordingFormatError
        (a ValueError) naming the file and line: missing columns, a value that is
        not a number or not finite, time not increasing, fewer than MIN_SAMPLES
        or more than MAX_SAMPLES samples, a recording longer than MAX_DURATION_S,
        a file larger than MAX_FILE_BYTES or not a regular file, a bad header.
    OSError
        When the file cannot be read.
    """
    path = Path(path)
    try:
        data = storage.read_limited(path, MAX_FILE_BYTES, "gesture recording")
    except ValueError as error:
        raise RecordingFormatError(path, None, str(error).split(": ", 1)[-1]) from None
    try:
        text = data.decode("utf-8-sig")   # a spreadsheet's byte-order mark is fine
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


def _manifest_error(path, message):
    return RecordingFormatError(path, None, message)


def load_manifest(folder) -> dict | None:
    """The folder's ``vocabulary.json`` as a checked dict, or None when there is none.

    Checked: ``gestures`` is an object whose keys are valid labels
    (``storage.check_label``) and whose entries are objects; an entry's
    ``group`` and ``description`` are strings, its ``train`` and ``test`` lists
    of relative paths of files inside the folder (no ``..`` out of it, no
    absolute path, no link leading out). Raises RecordingFormatError.
    """
    folder = Path(folder)
    path = folder / MANIFEST_NAME
    if not path.exists():
        return None
    try:
        data = storage.read_limited(path, MAX_MANIFEST_BYTES, "vocabulary manifest")
    except ValueError as error:
        raise _manifest_error(path, str(error).split(": ", 1)[-1]) from None
    try:
        manifest = storage.load_json_text(data.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise _manifest_error(path, f"not a UTF-8 text file ({error.reason})") from None
    except ValueError as error:
        line = getattr(error, "lineno", None)
        reason = getattr(error, "msg", None) or str(error)
        raise RecordingFormatError(path, line, f"not valid JSON ({reason})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("gestures"), dict):
        raise _manifest_error(path, "expected an object with a 'gestures' object")
    for label, entry in manifest["gestures"].items():
        try:
            storage.check_label(label)
        except storage.LabelError as error:
            raise _manifest_error(path, f"gesture {error}") from None
        if not isinstance(entry, dict):
            raise _manifest_error(path, f"gesture {label!r}: expected an object, "
                                        f"got {type(entry).__name__}")
        for key in ("group", "description"):
            if entry.get(key) is not None and not isinstance(entry[key], str):
                raise _manifest_error(path, f"gesture {label!r}: {key!r} must be a string")
        for split in SPLITS:
            names = entry.get(split, [])
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                raise _manifest_error(path, f"gesture {label!r}: {split!r} must be a list of "
                                            "file names")
            for name in names:
                _manifest_file(folder, path, label, name)
    return manifest


def _manifest_file(folder: Path, manifest_path: Path, label: str, name: str) -> Path:
    """``folder / name`` for a file listed in the manifest, checked to stay in the folder."""
    relative = Path(name)
    if (not name or "\x00" in name or relative.is_absolute() or relative.drive
            or ".." in relative.parts or not storage.inside_folder(folder, folder / relative)):
        raise _manifest_error(manifest_path, f"gesture {label!r}: {storage.excerpt(name)} is "
                                             "not a file inside the vocabulary folder")
    return folder / relative


def manifest_groups(manifest: dict | None) -> dict:
    """``label -> limb group`` from a checked manifest (empty for None)."""
    if not manifest:
        return {}
    return {label: entry["group"] for label, entry in manifest["gestures"].items()
            if entry.get("group")}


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
        ones, with their messages, in ``result.problems`` (a damaged
        ``vocabulary.json`` too, when no split is asked for): nothing is
        silently lost.

    Returns
    -------
    Vocabulary
        A dict label -> recordings (sorted by file name), with ``files``,
        ``groups`` and ``problems`` attributes.
    """
    if errors not in ("raise", "report"):
        raise ValueError(f"errors must be 'raise' or 'report', got {errors!r}")
    if split is not None and split not in SPLITS:
        raise ValueError(f"split must be None, 'train' or 'test', got {storage.excerpt(split)}")
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such vocabulary folder")
    problems = []
    try:
        manifest = load_manifest(folder)
    except RecordingFormatError as error:
        if errors == "raise" or split is not None:
            raise
        manifest = None
        problems.append(FileProblem(error.path, str(error)))
    groups = manifest_groups(manifest)
    if split is not None:
        if manifest is None:
            raise ValueError(f"{folder}: split={split!r} needs a {MANIFEST_NAME}")
        paths = sorted(folder / name for entry in manifest["gestures"].values()
                       for name in entry.get(split, []))
    else:
        paths = sorted(folder.rglob("*.csv"))
    recordings: dict = {}
    files: dict = {}
    for path in paths:
        try:
            if not storage.inside_folder(folder, path):  # a symbolic link leading out
                raise RecordingFormatError(path, None, "leads outside the vocabulary folder")
            recording = load_recording(path)
            label = recording.label
            if label is None:
                if path.parent == folder:
                    raise RecordingFormatError(path, 1, "no label: give one in the header or put "
                                                        "the file in a folder named after it")
                try:
                    label = storage.check_label(path.parent.name)
                except storage.LabelError as error:
                    raise RecordingFormatError(path, None, f"the folder name as {error}") from None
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
