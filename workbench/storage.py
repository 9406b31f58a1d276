"""Where the workbench keeps its files, and how it writes them.

One place for every rule about names and files, used by the command line and
the app alike:

- ``check_label``: what a gesture label may be (it becomes part of a file name);
- ``default_recordings_dir`` / ``new_recording_path``: the recordings folder
  (the user's data folder from platformdirs, or ``$WORKBENCH_RECORDINGS``) and
  the names of the files in it, checked to stay inside it;
- ``check_output``: what an output path may name (a regular file or nothing);
- ``atomic_write`` / ``atomic_output``: every file the workbench writes goes to
  a short-named temporary file in the same folder, is flushed to disk and then
  replaces the target in one step, so a full disk or a crash never destroys
  the previous good file; the new file gets the mode the umask gives;
- ``load_json_text``: JSON with a nesting limit, no NaN or Infinity;
- ``excerpt``: the short, escaped quote of file content an error message shows;
- ``merge_vocabularies`` and ``set_aside`` for the app's recordings folder.

The limits are listed in ``docs/limits.md``.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import stat
import time
from contextlib import contextmanager
from pathlib import Path

from workbench.resources import APP_NAME, user_data_dir

__all__ = [
    "MAX_LABEL_LENGTH", "MAX_JSON_DEPTH", "RECORDINGS_ENV", "APP_NAME",
    "LabelError", "OutputPathError", "check_label", "is_valid_label", "excerpt",
    "default_recordings_dir", "recording_file_name", "new_recording_path", "inside_folder",
    "check_output", "atomic_write", "atomic_output", "load_json_text", "json_depth",
    "read_limited", "merge_vocabularies", "set_aside",
]

RECORDINGS_ENV = "WORKBENCH_RECORDINGS"
MAX_LABEL_LENGTH = 64
LABEL_PUNCTUATION = "_-. "
MAX_JSON_DEPTH = 32
EXCERPT_LENGTH = 40
DAMAGED_SUFFIX = ".damaged"


class LabelError(ValueError):
    """A gesture label that breaks the label rule (see ``check_label``)."""


class OutputPathError(ValueError):
    """An output path the workbench refuses to write."""


# ---------------------------------------------------------------------------
# Messages


def excerpt(text, limit: int = EXCERPT_LENGTH) -> str:
    """A short quote of ``text`` for an error message: at most ``limit``
    characters, escaped (``repr``: no raw control or NUL bytes), with ``...``
    when cut."""
    if not isinstance(text, (str, bytes)):
        shown = repr(text) if isinstance(text, (int, float, bool, type(None))) \
            else f"<{type(text).__name__}>"
        return shown if len(shown) <= limit else shown[:limit] + "..."
    cut = text[:limit]
    return repr(cut) + ("..." if len(text) > limit else "")


# ---------------------------------------------------------------------------
# Labels


def _label_problem(label) -> str | None:
    if not isinstance(label, str):
        return f"must be a string, got {type(label).__name__}"
    if not label:
        return "is empty"
    if len(label) > MAX_LABEL_LENGTH:
        return f"has {len(label)} characters (at most {MAX_LABEL_LENGTH})"
    if label in (".", ".."):
        return "is a folder name"
    if label[0] in ".- ":
        return "starts with '.', '-' or a space"
    if label[-1] == " ":
        return "ends with a space"
    bad = next((c for c in label if not (c.isalnum() or c in LABEL_PUNCTUATION)), None)
    if bad is not None:
        return f"holds {bad!r}"
    return None


def is_valid_label(label) -> bool:
    return _label_problem(label) is None


def check_label(label, where: str | None = None) -> str:
    """Return ``label`` if it is a valid gesture label, else raise LabelError.

    The rule: 1 to MAX_LABEL_LENGTH characters, each a letter, a digit, ``_``,
    ``-``, ``.`` or a space, not starting with ``.``, ``-`` or a space and not
    ending with a space (so never ``.`` or ``..``, never a hidden file or an
    option). A label becomes part of a file name; with this rule it can never
    hold a path separator or a control character.
    """
    problem = _label_problem(label)
    if problem is None:
        return label
    shown = excerpt(label) if isinstance(label, str) else type(label).__name__
    prefix = f"{where}: " if where else ""
    raise LabelError(f"{prefix}label {shown} {problem}; a label is 1 to {MAX_LABEL_LENGTH} "
                     f"letters, digits, '_', '-', '.' or inner spaces, not starting with '.' or '-'")


# ---------------------------------------------------------------------------
# The recordings folder


def default_recordings_dir() -> Path:
    """Where recordings go when no folder is given: ``$WORKBENCH_RECORDINGS``
    when set, else ``recordings`` in the user's data folder for this app
    (platformdirs: ``~/.local/share/cartoon-motion-workbench`` on Linux, or
    ``$XDG_DATA_HOME/...``; ``~/Library/Application Support/...`` on macOS;
    ``%LOCALAPPDATA%\\...`` on Windows). Never the current directory."""
    override = os.environ.get(RECORDINGS_ENV, "").strip()
    if override:
        return Path(override).expanduser().resolve()
    return (user_data_dir() / "recordings").resolve()


def inside_folder(folder, path) -> bool:
    """Whether ``path`` (symbolic links resolved) lies inside ``folder``."""
    folder = Path(folder).resolve()
    try:
        return Path(path).resolve().is_relative_to(folder)
    except (OSError, RuntimeError):  # a symbolic link loop
        return False


def recording_file_name(label: str, stamp: str, index: int) -> str:
    """``<label>-<stamp>-<index>.csv`` for a checked label."""
    check_label(label)
    return f"{label}-{stamp}-{int(index):03d}.csv"


def new_recording_path(folder, label: str, index: int = 0, stamp: str | None = None) -> Path:
    """A path in ``folder`` for a new recording of ``label`` that names no
    existing file (the index goes up until it is free) and stays inside the
    folder (checked after resolving links)."""
    folder = Path(folder)
    stamp = stamp or time.strftime("%Y%m%d-%H%M%S")
    index = int(index)
    while True:
        path = folder / recording_file_name(label, stamp, index)
        if not os.path.lexists(path):
            break
        index += 1
    if not inside_folder(folder, path) or path.parent != folder:
        raise OutputPathError(f"{path}: a recording's file must stay inside {folder}")
    return path


def merge_vocabularies(base: dict, addition: dict) -> dict:
    """``label -> list`` with the lists of ``addition`` appended to those of
    ``base`` (a new dict; neither argument changes)."""
    merged = {label: list(items) for label, items in base.items()}
    for label, items in addition.items():
        merged.setdefault(label, []).extend(items)
    return merged


def set_aside(path) -> Path | None:
    """Rename a file that could not be read to ``<name>.damaged`` (numbered when
    that exists), so that it is kept but no longer loaded. Returns the new path,
    or None when it could not be moved."""
    path = Path(path)
    for number in range(1, 100):
        suffix = DAMAGED_SUFFIX if number == 1 else f"{DAMAGED_SUFFIX}{number}"
        target = path.with_name(path.name + suffix)
        if os.path.lexists(target):
            continue
        try:
            os.rename(path, target)
        except OSError:
            return None
        return target
    return None


# ---------------------------------------------------------------------------
# Reading with limits


def read_limited(path, limit: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, refused (ValueError naming the
    file) when it is not a regular file or is larger than ``limit`` bytes.

    The size is checked before anything is read, and the read itself stops at
    ``limit + 1`` bytes, so a file growing meanwhile cannot exceed it.
    """
    path = Path(path)
    # O_NONBLOCK: opening a FIFO does not wait for a writer (it is refused below).
    handle = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    with os.fdopen(handle, "rb") as stream:
        info = os.fstat(stream.fileno())
        if stat.S_ISDIR(info.st_mode):
            raise IsADirectoryError(f"{path}: is a directory, not a {what}")
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{path}: not a regular file (a device, FIFO or socket), "
                             f"not a {what}")
        if info.st_size > limit:
            raise ValueError(f"{path}: {info.st_size} bytes; a {what} is at most {limit} bytes")
        data = stream.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"{path}: more than {limit} bytes; a {what} is at most {limit} bytes")
    return data


def _refuse_constant(name):
    raise ValueError(f"{name} is not a number JSON allows")


def json_depth(value) -> int:
    """Nesting depth of a parsed JSON value (a scalar is 0), computed without recursion."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            deepest = max(deepest, depth)
            continue
        deepest = max(deepest, depth + 1)
        stack.extend((child, depth + 1) for child in children)
    return deepest


def load_json_text(text: str, max_depth: int = MAX_JSON_DEPTH):
    """Parse JSON, refusing NaN/Infinity, numbers that overflow a float, and
    nesting deeper than ``max_depth``. Raises ValueError (``json.JSONDecodeError``
    for a syntax error, with its ``lineno``)."""
    try:
        value = json.loads(text, parse_constant=_refuse_constant)
    except RecursionError:
        raise ValueError(f"nested more than {max_depth} levels deep") from None
    depth = json_depth(value)
    if depth > max_depth:
        raise ValueError(f"nested {depth} levels deep (at most {max_depth})")
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
        elif isinstance(item, float) and not math.isfinite(item):
            raise ValueError("a number overflows (it would be infinite)")
    return value


# ---------------------------------------------------------------------------
# Writing


def check_output(path, *, overwrite: bool = True, what: str = "output") -> Path:
    """Check that ``path`` may be written, before any work is done for it.

    Refused (OutputPathError, a ValueError): a directory, anything that exists
    and is not a regular file (a device node, a FIFO, a socket), an existing
    file when ``overwrite`` is False, a parent that is not a folder or cannot be
    written. A missing parent folder is fine (the writer creates it).
    """
    path = Path(path)
    if not path.name or path.name in (".", ".."):
        raise OutputPathError(f"{path}: not a file name for the {what}")
    try:
        info = os.stat(path)
    except FileNotFoundError:
        info = None
    except OSError as error:
        raise OutputPathError(f"{path}: cannot be checked as the {what} ({error.strerror})") from None
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise OutputPathError(f"{path}: is a directory; give a file name for the {what}")
        if not stat.S_ISREG(info.st_mode):
            raise OutputPathError(f"{path}: not a regular file (a device, FIFO or socket); "
                                  f"refusing to replace it with the {what}")
        if not overwrite:
            raise OutputPathError(f"{path}: already exists; give --force to replace it")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputPathError(f"{path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputPathError(f"{path}: the folder {parent} cannot be written")
    return path


def _open_temporary(folder: Path, mode: int | None = None) -> tuple[int, Path]:
    # A short name, whatever the target's length (a 255-byte target name still
    # works), created exclusively with mode 0o666 so the umask decides the mode,
    # or with ``mode`` itself (a private key's 0o600 from its first byte on).
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        temporary = folder / f".wb-{secrets.token_hex(4)}.tmp"
        try:
            handle = os.open(temporary, flags, 0o666 if mode is None else mode)
            if mode is not None and hasattr(os, "fchmod"):
                os.fchmod(handle, mode)  # the umask could only have removed bits
            return handle, temporary
        except FileExistsError:
            continue
    raise FileExistsError(f"{folder}: could not create a temporary file")


def _sync_folder(folder: Path) -> None:
    try:
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return  # not possible on every system (Windows); the data itself is synced
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)


@contextmanager
def atomic_output(path, *, overwrite: bool = True, what: str = "output", mode: int | None = None):
    """``with atomic_output(path) as stream: stream.write(b"...")``: a binary
    stream on a temporary file beside ``path`` that replaces ``path`` when the
    block ends without an error (flushed and fsynced first); on an error the
    temporary file is removed and ``path`` is untouched. ``mode`` (for example
    0o600 for a private key) replaces the umask's mode."""
    path = check_output(path, overwrite=overwrite, what=what)
    folder = path.parent
    folder.mkdir(parents=True, exist_ok=True)
    handle, temporary = _open_temporary(folder, mode)
    try:
        with os.fdopen(handle, "wb") as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        check_output(path, overwrite=overwrite, what=what)  # nothing slipped in meanwhile
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise
    _sync_folder(folder)


def atomic_write(path, data, *, encoding: str = "utf-8", overwrite: bool = True,
                 what: str = "output", mode: int | None = None) -> Path:
    """Write ``data`` (bytes, or str encoded with ``encoding``) to ``path``
    atomically (see ``atomic_output``; ``mode`` as there). Returns the path."""
    if isinstance(data, str):
        data = data.encode(encoding)
    with atomic_output(path, overwrite=overwrite, what=what, mode=mode) as stream:
        stream.write(data)
    return Path(path)
