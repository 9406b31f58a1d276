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

Units: BVH files do not say what their unit is. ``load_bvh`` measures the
height of the character (largest extent of the posed skeleton over a few
frames) and picks the nearest common unit (meter, centimeter, millimeter,
inch, or the CMU unit of 1/0.45 inch), stored as ``Motion.unit_scale`` in
meters per file unit, so every threshold elsewhere can be given in meters.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from workbench.motion.skeleton import CHANNEL_NAMES, Motion, Skeleton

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


class BVHError(ValueError):
    """A BVH file that cannot be read; the message names the file and line."""


class _Tokens:
    """The hierarchy section as a stream of (token, line number)."""

    def __init__(self, lines: list[str], source: str):
        self.source = source
        self.items: list[tuple[str, int]] = []
        self.motion_line = None  # index into lines of the MOTION keyword
        for number, line in enumerate(lines, start=1):
            words = line.replace("{", " { ").replace("}", " } ").split()
            if words and words[0].upper() == "MOTION":
                self.motion_line = number
                break
            self.items.extend((word, number) for word in words)
        self.position = 0

    def error(self, message: str, line: int | None = None) -> BVHError:
        if line is None:
            line = self.items[min(self.position, len(self.items) - 1)][1] if self.items else 1
        return BVHError(f"{self.source}, line {line}: {message}")

    def peek(self) -> str | None:
        return self.items[self.position][0] if self.position < len(self.items) else None

    def next(self, what: str) -> tuple[str, int]:
        if self.position >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise self.error(f"file ends inside the HIERARCHY section while expecting {what}", last)
        item = self.items[self.position]
        self.position += 1
        return item

    def expect(self, word: str) -> int:
        token, line = self.next(repr(word))
        if token.upper() != word.upper():
            raise self.error(f"expected {word!r}, found {token!r}", line)
        return line

    def number(self, what: str) -> float:
        token, line = self.next(what)
        try:
            value = float(token)
        except ValueError:
            raise self.error(f"expected a number for {what}, found {token!r}", line) from None
        if not math.isfinite(value):
            raise self.error(f"{what} is not a finite number ({token!r})", line)
        return value


def _parse_hierarchy(tokens: _Tokens):
    names: list[str] = []
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    channels: list[tuple[str, ...]] = []
    end_sites: list[bool] = []

    def parse_body(index: int, is_end: bool):
        tokens.expect("{")
        while True:
            token, line = tokens.next("'}' or a joint keyword")
            keyword = token.upper()
            if keyword == "}":
                return
            if keyword == "OFFSET":
                offsets[index] = tuple(tokens.number(f"OFFSET of {names[index]!r}") for _ in range(3))
            elif keyword == "CHANNELS":
                if is_end:
                    raise tokens.error(f"End Site of {names[parents[index]]!r} cannot have CHANNELS", line)
                count_token, count_line = tokens.next("the number of channels")
                if not count_token.isdigit():
                    raise tokens.error(f"expected the number of channels, found {count_token!r}", count_line)
                found = []
                for _ in range(int(count_token)):
                    name, name_line = tokens.next("a channel name")
                    canonical = _CHANNEL_LOOKUP.get(name.lower())
                    if canonical is None:
                        raise tokens.error(
                            f"unknown channel {name!r} on joint {names[index]!r} "
                            f"(expected one of {', '.join(CHANNEL_NAMES)})", name_line)
                    found.append(canonical)
                if len(set(found)) != len(found):
                    raise tokens.error(f"repeated channel on joint {names[index]!r}", line)
                channels[index] = tuple(found)
            elif keyword == "JOINT":
                child_name, _ = tokens.next("a joint name")
                child = add_point(child_name, index, False)
                parse_body(child, False)
            elif keyword == "END":
                tokens.expect("Site")
                end_name = f"{names[index]}_end"
                suffix = 2
                while end_name in names:  # a joint with two End Sites
                    end_name, suffix = f"{names[index]}_end{suffix}", suffix + 1
                child = add_point(end_name, index, True)
                parse_body(child, True)
            else:
                raise tokens.error(f"unexpected {token!r} in the HIERARCHY section", line)

    def add_point(name: str, parent: int, is_end: bool) -> int:
        names.append(name)
        parents.append(parent)
        offsets.append((0.0, 0.0, 0.0))
        channels.append(())
        end_sites.append(is_end)
        return len(names) - 1

    tokens.expect("HIERARCHY")
    token, line = tokens.next("ROOT")
    if token.upper() != "ROOT":
        raise tokens.error(f"expected ROOT, found {token!r}", line)
    root_name, _ = tokens.next("the root's name")
    parse_body(add_point(root_name, -1, False), False)
    if tokens.peek() is not None:
        token, line = tokens.next("MOTION")
        raise tokens.error(f"unexpected {token!r} after the root joint (a second ROOT is not supported)", line)
    if len(set(names)) != len(names):
        seen = set()
        duplicate = next(n for n in names if n in seen or seen.add(n))
        raise tokens.error(f"joint name {duplicate!r} appears twice")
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
        raise BVHError(f"{source}, line {number}: expected '{key}:', found {line.strip()!r}")
    return rest.strip()


def parse_bvh(text: str, source: str = "<string>", unit_scale: float | None = None) -> Motion:
    """Parse the text of a BVH file into a :class:`Motion`.

    Parameters
    ----------
    text : str
    source : str
        Used in error messages and stored as ``Motion.source``.
    unit_scale : float, optional
        Meters per file unit; detected from the skeleton's height when None.
    """
    lines = text.splitlines()
    tokens = _Tokens(lines, source)
    skeleton = _parse_hierarchy(tokens)
    if tokens.motion_line is None:
        raise BVHError(f"{source}, line {len(lines)}: no MOTION section")
    # The lines after MOTION that hold something, with their numbers.
    rest = [(n, line) for n, line in enumerate(lines[tokens.motion_line:], start=tokens.motion_line + 1)
            if line.strip()]
    if len(rest) < 2:
        raise BVHError(f"{source}, line {tokens.motion_line}: MOTION section lacks 'Frames:' and 'Frame Time:'")
    (frames_no, frames_line), (time_no, time_line) = rest[0], rest[1]
    frames_text = _header_value(frames_line, "Frames", source, frames_no)
    if not frames_text.isdigit():
        raise BVHError(f"{source}, line {frames_no}: 'Frames:' needs a whole number, found {frames_text!r}")
    n_frames = int(frames_text)
    time_text = _header_value(time_line, "Frame Time", source, time_no)
    try:
        frame_time = float(time_text)
    except ValueError:
        raise BVHError(f"{source}, line {time_no}: 'Frame Time:' needs a number, found {time_text!r}") from None
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise BVHError(f"{source}, line {time_no}: 'Frame Time:' must be positive, found {time_text!r}")

    n_channels = sum(len(c) for c in skeleton.channels)
    frame_lines = rest[2:]
    if len(frame_lines) < n_frames:
        last = frame_lines[-1][0] if frame_lines else time_no
        raise BVHError(f"{source}, line {last}: motion is truncated: 'Frames: {n_frames}' "
                       f"but only {len(frame_lines)} frame lines")
    if len(frame_lines) > n_frames:
        raise BVHError(f"{source}, line {frame_lines[n_frames][0]}: more frame lines than "
                       f"'Frames: {n_frames}' announces")
    rows = [line.split() for _, line in frame_lines]
    for (number, _), row in zip(frame_lines, rows):
        if len(row) != n_channels:
            raise BVHError(f"{source}, line {number}: frame has {len(row)} values, "
                           f"the hierarchy declares {n_channels} channels")
    try:
        values = np.array(rows, dtype=np.float64).reshape(n_frames, n_channels)
    except ValueError:
        for (number, _), row in zip(frame_lines, rows):
            for word in row:
                try:
                    float(word)
                except ValueError:
                    raise BVHError(f"{source}, line {number}: {word!r} is not a number") from None
        raise
    bad = ~np.isfinite(values)
    if bad.any():
        frame, column = np.argwhere(bad)[0]
        raise BVHError(f"{source}, line {frame_lines[frame][0]}: value {column + 1} "
                       f"({rows[frame][column]!r}) is not a finite number")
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
        text = path.read_text(encoding="utf-8", errors="replace")
    except IsADirectoryError:
        raise BVHError(f"{path}: is a directory, not a BVH file") from None
    return parse_bvh(text, source=str(path), unit_scale=unit_scale)


def _format_numbers(array: np.ndarray) -> list[str]:
    # 12 significant digits reproduce every channel far below 1e-6.
    return [" ".join(f"{v:.12g}" for v in row) for row in np.asarray(array, dtype=np.float64)]


def format_bvh(motion: Motion) -> str:
    """The text of a BVH file for ``motion`` (End Sites written as End Site)."""
    skeleton = motion.skeleton
    parents = np.asarray(skeleton.parents)
    children = [[] for _ in range(skeleton.n_points)]
    for index, parent in enumerate(parents):
        if parent >= 0:
            children[parent].append(index)
    out = ["HIERARCHY"]

    def write(index: int, depth: int):
        pad = "\t" * depth
        offset = " ".join(f"{v:.12g}" for v in skeleton.offsets[index])
        if skeleton.is_end_site[index]:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {offset}", f"{pad}}}"])
            return
        keyword = "ROOT" if parents[index] < 0 else "JOINT"
        out.extend([f"{pad}{keyword} {skeleton.names[index]}", f"{pad}{{", f"{pad}\tOFFSET {offset}"])
        chans = skeleton.channels[index]
        if chans:
            out.append(f"{pad}\tCHANNELS {len(chans)} {' '.join(chans)}")
        for child in children[index]:
            write(child, depth + 1)
        out.append(f"{pad}}}")

    roots = np.flatnonzero(parents < 0)
    if len(roots) != 1:
        raise ValueError(f"a BVH file needs exactly one root, this skeleton has {len(roots)}")
    write(int(roots[0]), 0)
    out.append("MOTION")
    out.append(f"Frames: {motion.n_frames}")
    out.append(f"Frame Time: {motion.frame_time:.10g}")
    out.extend(_format_numbers(motion.values))
    return "\n".join(out) + "\n"


def save_bvh(motion: Motion, path) -> Path:
    """Write ``motion`` as a BVH file; returns the path."""
    path = Path(path)
    path.write_text(format_bvh(motion), encoding="utf-8", newline="\n")
    return path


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
