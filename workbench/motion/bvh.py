"""Reading and writing BVH files as they are found in the wild.

What the reader accepts:

- any order of the six channel names on any joint, in degrees and file units;
- position channels on any joint: they REPLACE the joint's OFFSET as its
  local translation (the Bandai Namco clips have six channels on every joint);
- End Sites, kept as leaf points named ``"<parent>_end"`` with no channels
  (``Skeleton.is_end_site``) and written back as End Sites;
- tabs, CRLF or mixed line ends, several tokens on one line, blank lines.

A malformed file raises :class:`BVHError` (a ``ValueError``) whose message names
the file and the line: a truncated motion section, a frame with the wrong number
of values, an unknown channel, a value that is not a finite number.

Limits (``docs/limits.md``): MAX_FILE_BYTES per file, MAX_POINTS joints and End
Sites (read without recursion, so a deep chain is fine), names of at most
MAX_NAME_LENGTH characters, at most 6 channels per joint, frames x points at
most MAX_FRAME_POINTS, numbers within MAX_ABS_VALUE, a frame time within
FRAME_TIME_RANGE. ``Frames:`` is checked against the length of the text before
the values are allocated.

Units: BVH files do not say what their unit is. ``load_bvh`` measures the
height of the character (largest extent of the posed skeleton over a few
frames) and picks the nearest common unit (meter, centimeter, millimeter,
inch, or the CMU unit of 1/0.45 inch), stored as ``Motion.unit_scale`` in
meters per file unit, so every threshold elsewhere can be given in meters.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from workbench.motion.skeleton import CHANNEL_NAMES, Motion, Skeleton
from workbench.storage import atomic_write, excerpt, read_limited

__all__ = ["BVHError", "load_bvh", "save_bvh", "parse_bvh", "format_bvh", "detect_unit_scale",
           "motion_with_positions", "save_exaggerated_bvh"]

# A standing adult, used only to guess the unit of a file.
ASSUMED_HEIGHT_M = 1.7
# Common units of BVH files, meters per unit. CMU's converted ASF files use
# 1/0.45 inch (about 5.6 cm).
KNOWN_UNITS = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "inch": 0.0254,
    "cmu": 0.0254 / 0.45,
}

_CHANNEL_LOOKUP = {name.lower(): name for name in CHANNEL_NAMES}

# Limits (docs/limits.md). Character rigs have tens of joints (CMU 38 points,
# Bandai Namco 27, a rig with fingers about 150), clips minutes of frames.
MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_POINTS = 1024                      # joints and End Sites
MAX_NAME_LENGTH = 256                  # characters of a joint name
MAX_HIERARCHY_TOKENS = 40 * MAX_POINTS  # words of the HIERARCHY section
MAX_FRAME_POINTS = 1_500_000           # frames x points: the pipeline needs ~500 bytes each
MAX_ABS_VALUE = 1e7                    # |OFFSET| and |channel value|, file units or degrees
FRAME_TIME_RANGE = (1e-5, 10.0)        # seconds per frame


class BVHError(ValueError):
    """A BVH file that cannot be read; the message names the file and line."""


class _Lines:
    """The lines of a text with their numbers, produced one at a time (a file
    of millions of short lines is never held as a list). ``\r\n`` and ``\r``
    line ends are both understood."""

    def __init__(self, text: str):
        if "\r" in text:
            text = text.replace("\r\n", "\n").replace("\r", "\n")
        self.text = text
        self.position = 0  # offset of the next line in ``text``
        self.number = 0    # number of the line last returned

    def next(self) -> str | None:
        text = self.text
        if self.position >= len(text):
            return None
        end = text.find("\n", self.position)
        if end < 0:
            end = len(text)
        line = text[self.position:end]
        self.position = end + 1
        self.number += 1
        return line

    def remaining(self) -> int:
        return max(0, len(self.text) - self.position)


_TOKEN = re.compile(r"[{}]|[^\s{}]+")


class _Tokens:
    """The HIERARCHY section as a stream of (token, line number), read lazily up
    to the line starting with MOTION; at most MAX_HIERARCHY_TOKENS tokens."""

    def __init__(self, lines: _Lines, source: str):
        self.lines = lines
        self.source = source
        self.motion_line = None  # number of the line holding the MOTION keyword
        self._words = iter(())
        self._line = 0
        self._peeked = None
        self.count = 0
        self.last_line = 1

    def error(self, message: str, line: int | None = None) -> BVHError:
        return BVHError(f"{self.source}, line {self.last_line if line is None else line}: {message}")

    def _read(self) -> tuple[str, int] | None:
        while True:
            for match in self._words:
                return match.group(), self._line
            if self.motion_line is not None:
                return None
            line = self.lines.next()
            if line is None:
                return None
            stripped = line.lstrip()
            if stripped[:6].upper() == "MOTION" and stripped[6:7] in ("", " ", "\t"):
                self.motion_line = self.lines.number
                return None
            self._words, self._line = _TOKEN.finditer(line), self.lines.number

    def peek(self) -> str | None:
        if self._peeked is None:
            self._peeked = self._read() or ("", 0)
        return self._peeked[0] or None

    def next(self, what: str) -> tuple[str, int]:
        item = self._peeked if self._peeked is not None else self._read()
        self._peeked = None
        if item is None or not item[0]:
            raise self.error(f"file ends inside the HIERARCHY section while expecting {what}")
        self.count += 1
        if self.count > MAX_HIERARCHY_TOKENS:
            raise self.error(f"the HIERARCHY section is longer than {MAX_HIERARCHY_TOKENS} words",
                             item[1])
        self.last_line = item[1]
        return item

    def expect(self, word: str) -> int:
        token, line = self.next(repr(word))
        if token.upper() != word.upper():
            raise self.error(f"expected {word!r}, found {excerpt(token)}", line)
        return line

    def number(self, what: str) -> float:
        token, line = self.next(what)
        try:
            value = float(token)
        except ValueError:
            raise self.error(f"expected a number for {what}, found {excerpt(token)}", line) from None
        if not math.isfinite(value):
            raise self.error(f"{what} is not a finite number ({excerpt(token)})", line)
        if abs(value) > MAX_ABS_VALUE:
            raise self.error(f"{what} is {value:g}, beyond the limit of {MAX_ABS_VALUE:g}", line)
        return value


def _parse_hierarchy(tokens: _Tokens) -> Skeleton:
    """The joint hierarchy, read without recursion (a chain thousands of joints
    deep is as easy as a flat one) and in linear time."""
    names: list[str] = []
    known: set[str] = set()
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: list[bool] = []
    end_counts: dict[int, int] = {}

    def add_point(name: str, parent: int, is_end: bool, line: int) -> int:
        if len(names) >= MAX_POINTS:
            raise tokens.error(f"more than {MAX_POINTS} joints and End Sites; a character "
                               f"skeleton has at most {MAX_POINTS}", line)
        if len(name) > MAX_NAME_LENGTH:
            raise tokens.error(f"joint name {excerpt(name)} is longer than {MAX_NAME_LENGTH} "
                               "characters", line)
        if name in known:
            raise tokens.error(f"joint name {excerpt(name)} appears twice", line)
        known.add(name)
        names.append(name)
        parents.append(parent)
        offsets.append((0.0, 0.0, 0.0))
        channels.append(())
        end_sites.append(is_end)
        return len(names) - 1

    def end_site_name(parent: int) -> str:
        # "<parent>_end", then "_end2", "_end3" for a joint with several End Sites.
        suffix = end_counts.get(parent, 1)
        name = f"{names[parent]}_end" if suffix == 1 else f"{names[parent]}_end{suffix}"
        while name in known:
            suffix += 1
            name = f"{names[parent]}_end{suffix}"
        end_counts[parent] = suffix + 1
        return name

    tokens.expect("HIERARCHY")
    token, line = tokens.next("ROOT")
    if token.upper() != "ROOT":
        raise tokens.error(f"expected ROOT, found {excerpt(token)}", line)
    root_name, line = tokens.next("the root's name")
    stack = [add_point(root_name, -1, False, line)]
    tokens.expect("{")
    while stack:
        index = stack[-1]
        is_end = end_sites[index]
        token, line = tokens.next("'}' or a joint keyword")
        keyword = token.upper()
        if keyword == "}":
            stack.pop()
        elif keyword == "OFFSET":
            offsets[index] = tuple(tokens.number(f"OFFSET of {excerpt(names[index])}")
                                   for _ in range(3))
        elif keyword == "CHANNELS":
            if is_end:
                raise tokens.error(f"End Site of {excerpt(names[parents[index]])} cannot have "
                                   "CHANNELS", line)
            count_token, count_line = tokens.next("the number of channels")
            if not (count_token.isdigit() and int(count_token) <= len(CHANNEL_NAMES)):
                raise tokens.error(f"expected the number of channels (0 to {len(CHANNEL_NAMES)}), "
                                   f"found {excerpt(count_token)}", count_line)
            found = []
            for _ in range(int(count_token)):
                name, name_line = tokens.next("a channel name")
                canonical = _CHANNEL_LOOKUP.get(name.lower())
                if canonical is None:
                    raise tokens.error(
                        f"unknown channel {excerpt(name)} on joint {excerpt(names[index])} "
                        f"(expected one of {', '.join(CHANNEL_NAMES)})", name_line)
                found.append(canonical)
            if len(set(found)) != len(found):
                raise tokens.error(f"repeated channel on joint {excerpt(names[index])}", line)
            channels[index] = tuple(found)
        elif keyword in ("JOINT", "END"):
            if is_end:
                raise tokens.error(f"End Site of {excerpt(names[parents[index]])} cannot have "
                                   "children", line)
            if keyword == "JOINT":
                child_name, name_line = tokens.next("a joint name")
                child = add_point(child_name, index, False, name_line)
            else:
                tokens.expect("Site")
                child = add_point(end_site_name(index), index, True, line)
            tokens.expect("{")
            stack.append(child)
        else:
            raise tokens.error(f"unexpected {excerpt(token)} in the HIERARCHY section", line)
    if tokens.peek() is not None:
        token, line = tokens.next("MOTION")
        raise tokens.error(f"unexpected {excerpt(token)} after the root joint (a second ROOT is "
                           "not supported)", line)
    return Skeleton(
        names=tuple(names),
        parents=np.asarray(parents, dtype=np.int64),
        offsets=np.asarray(offsets, dtype=np.float64).reshape(-1, 3),
        channels=tuple(channels),
        is_end_site=np.asarray(end_sites, dtype=bool),
    )


def _header_value(line: str, key: str, source: str, number: int) -> str:
    head, _, rest = line.partition(":")
    if " ".join(head.split()).lower() != key.lower():
        raise BVHError(f"{source}, line {number}: expected '{key}:', found {excerpt(line.strip())}")
    return rest.strip()


def _next_content(lines: _Lines) -> str | None:
    """The next line that holds something (None at the end of the text)."""
    while True:
        line = lines.next()
        if line is None or line.strip():
            return line


def _parse_row(words: list[str], source: str, number: int) -> list[float]:
    try:
        row = [float(word) for word in words]
    except ValueError:
        bad = next(word for word in words if not _is_float(word))
        raise BVHError(f"{source}, line {number}: {excerpt(bad)} is not a number") from None
    if not all(abs(value) <= MAX_ABS_VALUE for value in row):  # NaN fails too
        column = next(i for i, value in enumerate(row) if not abs(value) <= MAX_ABS_VALUE)
        raise BVHError(f"{source}, line {number}: value {column + 1} ({excerpt(words[column])}) "
                       f"is not a finite number within {MAX_ABS_VALUE:g}")
    return row


def _is_float(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def parse_bvh(text: str, source: str = "<string>", unit_scale: float | None = None) -> Motion:
    """Parse the text of a BVH file into a :class:`Motion`.

    Parameters
    ----------
    text : str
    source : str
        Used in error messages and stored as ``Motion.source``.
    unit_scale : float, optional
        Meters per file unit; detected from the skeleton's height when None.

    Every size the file declares (``Frames:``, the channels) is checked against
    the limits of ``docs/limits.md`` and against what the text can hold before
    the values are allocated.
    """
    if len(text) > MAX_FILE_BYTES:
        raise BVHError(f"{source}: longer than {MAX_FILE_BYTES} characters (the limit for a BVH "
                       "file)")
    lines = _Lines(text)
    tokens = _Tokens(lines, source)
    skeleton = _parse_hierarchy(tokens)
    if tokens.motion_line is None:
        raise BVHError(f"{source}, line {max(lines.number, 1)}: no MOTION section")
    n_channels = sum(len(c) for c in skeleton.channels)
    if n_channels == 0:
        raise BVHError(f"{source}, line {tokens.motion_line}: the hierarchy declares no channels, "
                       "so there is no motion")
    frames_line = _next_content(lines)
    frames_no = lines.number
    time_line = _next_content(lines) if frames_line is not None else None
    time_no = lines.number
    if frames_line is None or time_line is None:
        raise BVHError(f"{source}, line {tokens.motion_line}: MOTION section lacks 'Frames:' and "
                       "'Frame Time:'")
    frames_text = _header_value(frames_line, "Frames", source, frames_no)
    if not (frames_text.isdigit() and len(frames_text) <= 12):
        raise BVHError(f"{source}, line {frames_no}: 'Frames:' needs a whole number, found "
                       f"{excerpt(frames_text)}")
    n_frames = int(frames_text)
    if n_frames == 0:
        raise BVHError(f"{source}, line {frames_no}: 'Frames: 0': a clip needs at least one frame")
    time_text = _header_value(time_line, "Frame Time", source, time_no)
    try:
        frame_time = float(time_text)
    except ValueError:
        raise BVHError(f"{source}, line {time_no}: 'Frame Time:' needs a number, found "
                       f"{excerpt(time_text)}") from None
    low, high = FRAME_TIME_RANGE
    if not (math.isfinite(frame_time) and low <= frame_time <= high):
        raise BVHError(f"{source}, line {time_no}: 'Frame Time:' must be between {low:g} and "
                       f"{high:g} s, found {excerpt(time_text)}")
    # Declared sizes against the limits and against the text left, before allocating:
    # a frame line holds n_channels numbers, each at least one character and a separator.
    if n_frames * skeleton.n_points > MAX_FRAME_POINTS:
        raise BVHError(f"{source}, line {frames_no}: {n_frames} frames of {skeleton.n_points} "
                       f"points exceed the limit of {MAX_FRAME_POINTS} frame-points "
                       "(frames x joints)")
    if n_frames * 2 * n_channels > lines.remaining() + 1:
        raise BVHError(f"{source}, line {frames_no}: 'Frames: {n_frames}' of {n_channels} "
                       f"channels needs at least {n_frames * 2 * n_channels} characters, the "
                       f"file has {lines.remaining()} after 'Frame Time:': the motion is "
                       "truncated")
    values = np.empty((n_frames, n_channels))
    for frame in range(n_frames):
        line = _next_content(lines)
        if line is None:
            raise BVHError(f"{source}, line {lines.number}: motion is truncated: 'Frames: "
                           f"{n_frames}' but only {frame} frame lines")
        words = line.split(None, n_channels)
        if len(words) != n_channels:
            # Counted lazily: a runaway line is not split into a list.
            found = sum(1 for _ in re.finditer(r"\S+", line))
            raise BVHError(f"{source}, line {lines.number}: frame has {found} values, "
                           f"the hierarchy declares {n_channels} channels")
        values[frame] = _parse_row(words, source, lines.number)
    if _next_content(lines) is not None:
        raise BVHError(f"{source}, line {lines.number}: more frame lines than "
                       f"'Frames: {n_frames}' announces")
    metadata = {}
    if unit_scale is None:
        unit_scale, unit_name, height = detect_unit_scale(skeleton, values)
        metadata.update(unit=unit_name, height_units=height)
    return Motion(skeleton=skeleton, values=values, frame_time=frame_time,
                  unit_scale=float(unit_scale), source=source, metadata=metadata)


def detect_unit_scale(skeleton: Skeleton, values: np.ndarray) -> tuple[float, str, float]:
    """Guess meters per file unit from the height of the character.

    The height is the median, over up to 25 evenly spaced frames, of the posed
    skeleton's largest extent along X, Y or Z (the standing height, or the arm
    span of a T-pose, which is about the same; taking the largest axis makes it
    work for Z-up files and lying poses too). The scale that makes it
    ``ASSUMED_HEIGHT_M`` is snapped to the nearest unit of ``KNOWN_UNITS`` when
    within a factor of 2.

    Returns
    -------
    unit_scale : float, unit_name : str, height : float (file units)
    """
    from workbench.motion.kinematics import forward_kinematics_values

    frames = np.unique(np.linspace(0, len(values) - 1, min(len(values), 25)).astype(int))
    positions = forward_kinematics_values(skeleton, values[frames])
    extent = (positions.max(axis=1) - positions.min(axis=1)).max(axis=1)
    height = float(np.median(extent))
    if not height > 0:
        rest = positions[0] - positions[0].mean(axis=0)
        height = float(np.ptp(rest, axis=0).max()) or 1.0
    estimate = ASSUMED_HEIGHT_M / height
    name, scale = min(KNOWN_UNITS.items(), key=lambda kv: abs(math.log(kv[1] / estimate)))
    if abs(math.log(scale / estimate)) > math.log(2.0):
        return estimate, "estimated", height
    return scale, name, height


def load_bvh(path, unit_scale: float | None = None) -> Motion:
    """Read a BVH file. Raises BVHError (a ValueError) naming the file and line."""
    path = Path(path)
    try:
        data = read_limited(path, MAX_FILE_BYTES, "BVH file")
    except IsADirectoryError:
        raise BVHError(f"{path}: is a directory, not a BVH file") from None
    except ValueError as error:
        raise BVHError(str(error)) from None
    return parse_bvh(data.decode("utf-8", errors="replace"), source=str(path),
                     unit_scale=unit_scale)


def _format_numbers(array: np.ndarray) -> list[str]:
    # 12 significant digits reproduce every channel far below 1e-6.
    return [" ".join(f"{v:.12g}" for v in row) for row in np.asarray(array, dtype=np.float64)]


def format_bvh(motion: Motion) -> str:
    """The text of a BVH file for ``motion`` (End Sites written as End Site).

    The file lists the joints depth first and each frame's channels in that same
    order, whatever the order of the skeleton's points (parents first is enough).
    """
    skeleton = motion.skeleton
    parents = np.asarray(skeleton.parents)
    children = [[] for _ in range(skeleton.n_points)]
    for index, parent in enumerate(parents):
        if parent >= 0:
            children[parent].append(index)
    starts = np.cumsum([0] + [len(c) for c in skeleton.channels])
    columns: list[int] = []   # the values' columns in the order the file lists the channels
    out = ["HIERARCHY"]
    roots = np.flatnonzero(parents < 0)
    if len(roots) != 1:
        raise ValueError(f"a BVH file needs exactly one root, this skeleton has {len(roots)}")
    # Depth first without recursion: an entry is a point to open, or the
    # closing brace of one (negative: ~index) once its children are written.
    stack = [(int(roots[0]), 0)]
    while stack:
        index, depth = stack.pop()
        if index < 0:
            out.append("\t" * depth + "}")
            continue
        columns.extend(range(starts[index], starts[index + 1]))
        pad = "\t" * depth
        offset = " ".join(f"{v:.12g}" for v in skeleton.offsets[index])
        if skeleton.is_end_site[index]:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {offset}", f"{pad}}}"])
            continue
        keyword = "ROOT" if parents[index] < 0 else "JOINT"
        out.extend([f"{pad}{keyword} {skeleton.names[index]}", f"{pad}{{", f"{pad}\tOFFSET {offset}"])
        chans = skeleton.channels[index]
        if chans:
            out.append(f"{pad}\tCHANNELS {len(chans)} {' '.join(chans)}")
        stack.append((~index, depth))
        stack.extend((child, depth + 1) for child in reversed(children[index]))
    out.append("MOTION")
    out.append(f"Frames: {motion.n_frames}")
    out.append(f"Frame Time: {motion.frame_time:.10g}")
    out.extend(_format_numbers(np.asarray(motion.values)[:, columns]))
    return "\n".join(out) + "\n"


def save_bvh(motion: Motion, path) -> Path:
    """Write ``motion`` as a BVH file, atomically (``workbench.storage.atomic_write``);
    returns the path."""
    path = Path(path)
    return atomic_write(path, format_bvh(motion), what="BVH file")


POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")


def motion_with_positions(motion: Motion, positions: np.ndarray, points=None, rotations=None) -> Motion:
    """A Motion that reproduces ``positions`` exactly, for export.

    The rotations stay those of ``motion`` (so every bone keeps its orientation
    and a viewer such as Blender shows the same pose), and every joint gets
    position channels holding the local translation that puts it at its new
    place: t_j = R_parent^T (p_j - p_parent), with R_parent the parent's global
    rotation. This is how stretched limbs travel in a BVH file: the Bandai Namco
    clips carry position channels on every joint the same way, and Blender's
    importer reads such a channel as replacing the OFFSET (it keys the pose
    bone's location as the channel minus the OFFSET). The OFFSETs themselves
    are kept, so the rest pose is the clip's own.

    End Sites among ``points`` (default: every End Site whose position changes)
    cannot hold channels, so each becomes a joint with the three position
    channels and a zero-length End Site of its own named ``"<name>_end"``.

    Parameters
    ----------
    motion : Motion
    positions : array (F, J, 3), file units, for the J points of ``motion.skeleton``
    points : iterable of int, optional
    rotations : array (F, J, 3, 3), optional
        The global rotations of ``motion`` if already computed
        (``forward_kinematics_full``).

    Returns
    -------
    Motion whose forward kinematics equals ``positions`` for every original point
    (looked up by name; converted End Sites keep their names).
    """
    from workbench.motion.kinematics import forward_kinematics_full

    skeleton = motion.skeleton
    positions = np.asarray(positions, dtype=np.float64)
    expected = (motion.n_frames, skeleton.n_points, 3)
    if positions.shape != expected:
        raise ValueError(f"positions must have shape {expected}, got {positions.shape}")
    if rotations is None:
        rotations = forward_kinematics_full(motion)[1]
    parents = np.asarray(skeleton.parents)
    if points is None:
        original = forward_kinematics_full(motion)[0]
        moved = np.abs(positions - original).max(axis=(0, 2)) > 0
        points = np.flatnonzero(moved)
    convert = {int(p) for p in points if skeleton.is_end_site[int(p)]}

    # Local translations of every point in its parent's (original) frame, (F, J, 3).
    local = np.empty_like(positions)
    root = parents < 0
    local[:, root] = positions[:, root]
    child = np.flatnonzero(~root)
    delta = positions[:, child] - positions[:, parents[child]]
    local[:, child] = np.einsum("fjik,fji->fjk", rotations[:, parents[child]], delta)

    from workbench.motion.kinematics import channel_columns

    columns = channel_columns(skeleton)
    names, new_parents, offsets, channels, ends, blocks = [], [], [], [], [], []
    new_index = {}
    for index in range(skeleton.n_points):
        parent = int(parents[index])
        new_index[index] = len(names)
        names.append(skeleton.names[index])
        new_parents.append(-1 if parent < 0 else new_index[parent])
        offsets.append(skeleton.offsets[index])
        if skeleton.is_end_site[index] and index not in convert:
            channels.append(())
            ends.append(True)
            continue
        rotation_names = tuple(c for c in skeleton.channels[index] if c.endswith("rotation"))
        channels.append(POSITION_CHANNELS + rotation_names)
        ends.append(False)
        block = [local[:, index]]
        if rotation_names:
            block.append(motion.values[:, [columns[index][c] for c in rotation_names]])
        blocks.append(np.concatenate(block, axis=1))
        if index in convert:
            end_name = f"{skeleton.names[index]}_end"
            while end_name in skeleton.names or end_name in names:
                end_name += "_"
            names.append(end_name)
            new_parents.append(new_index[index])
            offsets.append(np.zeros(3))
            channels.append(())
            ends.append(True)
    exported = Skeleton(names=tuple(names), parents=np.asarray(new_parents, dtype=np.int64),
                        offsets=np.asarray(offsets, dtype=np.float64).reshape(-1, 3),
                        channels=tuple(channels), is_end_site=np.asarray(ends, dtype=bool))
    return Motion(skeleton=exported, values=np.concatenate(blocks, axis=1), frame_time=motion.frame_time,
                  unit_scale=motion.unit_scale, source=motion.source,
                  metadata={**motion.metadata, "exported_positions": True})


def save_exaggerated_bvh(motion: Motion, positions: np.ndarray, path, points=None) -> Path:
    """Write ``positions`` (F, J, 3) of ``motion``'s skeleton as a BVH file with
    per-joint position channels (see :func:`motion_with_positions`)."""
    return save_bvh(motion_with_positions(motion, positions, points), path)
