"""Recogniser files (JSON and NPZ): the one layer that writes, reads and checks them.

A recogniser's state is a tree of dicts, lists, scalars and float64/int64
arrays (see :meth:`GestureRecognizer._state`). It is written as

- JSON: arrays as ``{"__array__": nested list, "dtype": ..., "shape": [...]}``;
- NPZ: a zip of ``.npy`` members: ``header.npy`` (the tree as JSON text, a
  0-d unicode array) with every array replaced by ``{"__npz__": member}``.

Reading never trusts the file: it is checked against the limits below before
anything is allocated (the file's size, the JSON nesting depth, every NPZ
member's shape and dtype from its ``.npy`` header, read before the member
itself), only the members the header names are decompressed, pickles are
never loaded, and every value is then validated (types, sizes, shapes that
agree with each other, finite numbers, positive (definite) covariances,
probabilities that are non-negative and sum to 1). Any problem raises
:class:`ModelFileError`, a ValueError whose one-line message names the file
and the field. Writes go to a temporary file in the same folder that then
replaces the target (``os.replace``), so a failed save leaves the previous
file intact.
"""

from __future__ import annotations

import json
import math
import os
import re
import zipfile
from pathlib import Path

import numpy as np

from workbench.storage import MAX_LABEL_LENGTH, atomic_output, atomic_write, is_valid_label

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "READABLE_VERSIONS", "LIMITS", "ModelFileError", "read_model_file",
           "write_model_file"]

FORMAT_NAME = "workbench-gesture-recognizer"
FORMAT_VERSION = 4
# Versions this workbench reads. 4 added threshold_rule "threshold-model" (the
# pose-matched score against the threshold model made of every template's
# states), 3 threshold_rule "normalized" (the pose-matched score against the
# sample's own); versions 2 and 3 have the same fields, their rule ("own",
# "calibrated", "normalized") is in their settings and still applies.
READABLE_VERSIONS = (2, 3, 4)

# Documented in docs/limits.md ("Model files"); generous for real models
# (the bundled recipes use well under 1 % of each).
LIMITS = {
    "file_bytes": 32 * 2**20,          # the whole file, JSON or NPZ
    "json_depth": 32,                  # nesting of dicts and lists
    "npz_members": 10_000,             # entries in the zip archive
    "header_chars": 8 * 2**20,         # the NPZ header's JSON text
    "array_elements": 4_000_000,       # one array (32 MB of float64)
    "total_elements": 16_000_000,      # all arrays of one file
    "gestures": 1_000,
    "templates": 1_000,                # per gesture
    "label_chars": MAX_LABEL_LENGTH,
    "n_states": 1_024,
    "n_mix": 64,
    "n_features": 512,
    "n_frames": 10_000,
    "history": 100_000,                # EM iterations recorded per template
}
_ARRAY_DTYPES = {"float64": np.dtype("<f8"), "int64": np.dtype("<i8")}
_MEMBER_NAME = re.compile(r"[A-Za-z0-9_]{1,64}")
# Settings that size an allocation when the recogniser is used again.
_SIZE_SETTINGS = {"n_states": "n_states", "n_mix": "n_mix", "n_frames": "n_frames",
                  "n_components": "n_features", "n_copies": "templates", "n_iter": "history"}
_SUM_TOLERANCE = 1e-6


class ModelFileError(ValueError):
    """A recogniser file that cannot be read: ``"<file>: <field>: <problem>"``."""


def _short(value, limit: int = 40) -> str:
    """A short, escaped excerpt of a value for an error message."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


# ------------------------------------------------------------------ writing
def write_model_file(path, state: dict) -> Path:
    """Write ``state``: ``.json`` -> JSON, anything else NPZ (``.npz`` added
    when missing, as numpy would). Non-finite numbers are refused."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        text = json.dumps(_to_json(state), indent=1, allow_nan=False) + "\n"
        return atomic_write(path, text, what="recognizer file")
    arrays: dict[str, np.ndarray] = {}
    header = _extract_arrays(state, arrays)
    arrays["header"] = np.array(json.dumps(header, allow_nan=False))
    if path.suffix.lower() != ".npz":
        path = path.with_name(path.name + ".npz")
    with atomic_output(path, what="recognizer file") as stream:
        np.savez_compressed(stream, **arrays)
    return path


def _to_json(value):
    if isinstance(value, np.ndarray):
        return {"__array__": value.tolist(), "dtype": str(value.dtype), "shape": list(value.shape)}
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _extract_arrays(value, arrays: dict):
    if isinstance(value, np.ndarray):
        name = f"a{len(arrays)}"
        arrays[name] = value
        return {"__npz__": name}
    if isinstance(value, dict):
        return {str(k): _extract_arrays(v, arrays) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_extract_arrays(v, arrays) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


# ------------------------------------------------------------------ reading
def read_model_file(path) -> dict:
    """The validated state of a recogniser file (JSON or NPZ).

    Raises FileNotFoundError when there is no such file and
    :class:`ModelFileError` for anything else wrong with it.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such recognizer file")
    if not path.is_file():
        raise ModelFileError(f"{path}: not a regular file")
    size = path.stat().st_size
    if size > LIMITS["file_bytes"]:
        raise ModelFileError(f"{path}: {size} bytes, more than the {LIMITS['file_bytes']} "
                             "a recognizer file may have")
    budget = _Budget(path)
    try:
        if path.suffix.lower() == ".json":
            state = _parse_json(path.read_bytes(), path, budget, resolve=_json_array)
        else:
            state = _read_npz(path, budget)
        return _validate(state, path)
    except ModelFileError:
        raise
    except OSError as error:
        raise ModelFileError(f"{path}: cannot be read ({error.strerror or error})") from None


class _Budget:
    """Counts array elements across one file against ``total_elements``."""

    def __init__(self, path):
        self.path, self.used = path, 0

    def take(self, shape, where):
        count = math.prod(shape)
        if count > LIMITS["array_elements"]:
            raise ModelFileError(f"{self.path}: {where}: array of shape {tuple(shape)} has more "
                                 f"than {LIMITS['array_elements']} elements")
        self.used += count
        if self.used > LIMITS["total_elements"]:
            raise ModelFileError(f"{self.path}: arrays hold more than "
                                 f"{LIMITS['total_elements']} elements in all")


def _reject_constant(name):
    raise ValueError(f"{name} is not a number a recognizer file may hold")


def _parse_json(data: bytes, path, budget, resolve):
    """JSON text -> tree with arrays resolved by ``resolve(node, where)``."""
    try:
        tree = json.loads(data.decode("utf-8"), parse_constant=_reject_constant)
    except RecursionError:
        raise ModelFileError(f"{path}: nested deeper than {LIMITS['json_depth']} levels") from None
    except UnicodeDecodeError as error:
        raise ModelFileError(f"{path}: not UTF-8 text (byte {error.start})") from None
    except json.JSONDecodeError as error:
        raise ModelFileError(f"{path}: line {error.lineno}, column {error.colno}: not valid "
                             f"JSON ({error.msg})") from None
    except ValueError as error:
        raise ModelFileError(f"{path}: {error}") from None
    return _resolve_arrays(tree, path, budget, resolve)


def _resolve_arrays(tree, path, budget, resolve):
    """Walk the tree without recursion: check the depth, replace array nodes."""
    root = [tree]
    stack = [(root, 0, "", 0)]
    while stack:
        container, key, where, depth = stack.pop()
        value = container[key]
        if depth > LIMITS["json_depth"]:
            raise ModelFileError(f"{path}: nested deeper than {LIMITS['json_depth']} levels")
        if isinstance(value, dict):
            if "__array__" in value or "__npz__" in value:
                container[key] = resolve(value, where or "file", budget)
                continue
            keyed = where in ("templates", "thresholds", "groups", "samples", "n_trained")  # label keys
            for name in value:
                plain = isinstance(name, str) and name.isidentifier() and len(name) <= 40
                inner = (f"{where}[{_short(name)}]" if keyed or not plain else
                         f"{where}.{name}" if where else name)
                stack.append((value, name, inner, depth + 1))
        elif isinstance(value, list):
            for index in range(len(value)):
                stack.append((value, index, f"{where}[{index}]", depth + 1))
    return root[0]


def _json_array(node, where, budget):
    path = budget.path
    dtype = _ARRAY_DTYPES.get(node.get("dtype")) if isinstance(node.get("dtype"), str) else None
    if dtype is None:
        raise ModelFileError(f"{path}: {where}: unsupported array type {_short(node.get('dtype'))}")
    shape = node.get("shape")
    if (not isinstance(shape, list) or len(shape) > 8
            or not all(type(n) is int and 0 <= n for n in shape)):
        raise ModelFileError(f"{path}: {where}: array shape must be a list of at most 8 "
                             f"non-negative integers, got {_short(shape)}")
    budget.take(shape, where)
    values = node.get("__array__")
    try:
        array = np.array(values, dtype=dtype)
    except (ValueError, TypeError, OverflowError):
        raise ModelFileError(f"{path}: {where}: array values are not all numbers in a "
                             "rectangular nesting") from None
    if array.shape != tuple(shape):
        raise ModelFileError(f"{path}: {where}: array values have shape {array.shape}, the "
                             f"file declares {tuple(shape)}")
    return array


def _read_npz(path, budget) -> dict:
    with path.open("rb") as handle:
        magic = handle.read(6)
    if magic == b"\x93NUMPY":
        raise ModelFileError(f"{path}: a plain .npy array, not a recognizer archive (.npz)")
    if not zipfile.is_zipfile(path):
        raise ModelFileError(f"{path}: not an NPZ archive (expected a zip of .npy members)")
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > LIMITS["npz_members"]:
                raise ModelFileError(f"{path}: {len(members)} archive members, more than "
                                     f"{LIMITS['npz_members']}")
            by_name = {info.filename: info for info in members}
            header = _npz_member(archive, by_name, "header", path, kind="header")
            text = str(header[()])

            def resolve(node, where, budget):
                name = node.get("__npz__")
                if not isinstance(name, str) or not _MEMBER_NAME.fullmatch(name):
                    raise ModelFileError(f"{path}: {where}: bad array entry name {_short(name)}")
                return _npz_member(archive, by_name, name, path, kind="array", budget=budget,
                                   where=where)

            return _parse_json(text.encode("utf-8"), path, budget, resolve)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, NotImplementedError) as error:
        raise ModelFileError(f"{path}: damaged NPZ archive ({_short(str(error), 80)})") from None


def _npz_member(archive, by_name, name, path, *, kind, budget=None, where=None):
    """One .npy member, its header checked before its data is read."""
    where = where or name
    info = by_name.get(f"{name}.npy")
    if info is None:
        raise ModelFileError(f"{path}: {where}: no archive entry {name!r}")
    if info.file_size > LIMITS["file_bytes"]:
        raise ModelFileError(f"{path}: {where}: entry {name!r} declares {info.file_size} "
                             f"bytes, more than {LIMITS['file_bytes']}")
    fmt = np.lib.format
    with archive.open(info) as stream:
        try:
            version = fmt.read_magic(stream)
            reader = {(1, 0): fmt.read_array_header_1_0, (2, 0): fmt.read_array_header_2_0}.get(version)
            if reader is None:
                raise ValueError(f"unsupported .npy version {version}")
            shape, fortran_order, dtype = reader(stream, max_header_size=10_000)
        except (ValueError, SyntaxError, TypeError) as error:
            raise ModelFileError(f"{path}: {where}: entry {name!r} is not a valid .npy array "
                                 f"({_short(str(error), 80)})") from None
        if kind == "header":
            if dtype.kind != "U" or shape != () or dtype.itemsize // 4 > LIMITS["header_chars"]:
                raise ModelFileError(f"{path}: header: must be one text of at most "
                                     f"{LIMITS['header_chars']} characters, got dtype {dtype} "
                                     f"shape {shape}")
        else:
            if dtype not in _ARRAY_DTYPES.values() or len(shape) > 8:
                raise ModelFileError(f"{path}: {where}: entry {name!r} has dtype {dtype} and "
                                     f"shape {shape}; only float64/int64 arrays are read")
            budget.take(shape, where)
        count = math.prod(shape)
        data = stream.read(count * dtype.itemsize)
    if len(data) != count * dtype.itemsize:
        raise ModelFileError(f"{path}: {where}: entry {name!r} is shorter than its declared "
                             f"shape {shape}")
    array = np.frombuffer(data, dtype=dtype)
    array = array.reshape(shape[::-1]).T if fortran_order else array.reshape(shape)
    return array.copy()


# --------------------------------------------------------------- validation
class _Checker:
    """Type and value checks that raise one-line errors naming file and field."""

    def __init__(self, path):
        self.path = path

    def fail(self, where, problem):
        raise ModelFileError(f"{self.path}: {where}: {problem}")

    def dict(self, value, where, keys=()):
        if not isinstance(value, dict):
            self.fail(where, f"must be an object, got {type(value).__name__}")
        missing = [key for key in keys if key not in value]
        if missing:
            self.fail(where, f"missing field {missing[0]!r}")
        return value

    def list(self, value, where, limit):
        if not isinstance(value, list):
            self.fail(where, f"must be a list, got {type(value).__name__}")
        if len(value) > limit:
            self.fail(where, f"{len(value)} entries, more than {limit}")
        return value

    def text(self, value, where, limit=64, choices=None):
        if not isinstance(value, str):
            self.fail(where, f"must be text, got {type(value).__name__}")
        if not value or len(value) > limit:
            self.fail(where, f"must be 1 to {limit} characters long")
        if choices is not None and value not in choices:
            self.fail(where, f"must be one of {tuple(choices)}, got {_short(value)}")
        return value

    def integer(self, value, where, low=0, high=None):
        if type(value) is not int:
            self.fail(where, f"must be an integer, got {type(value).__name__}")
        if value < low or (high is not None and value > high):
            self.fail(where, f"{value} is outside {low}..{high}")
        return value

    def number(self, value, where, low=-math.inf):
        if type(value) not in (int, float) or not math.isfinite(value):
            self.fail(where, f"must be a finite number, got {_short(value)}")
        if value < low:
            self.fail(where, f"{value} is below {low}")
        return float(value)

    def boolean(self, value, where):
        if type(value) is not bool:
            self.fail(where, f"must be true or false, got {_short(value)}")
        return value

    def array(self, value, where, shape):
        """A finite float array of ``shape`` (None entries match any size)."""
        if not isinstance(value, np.ndarray):
            self.fail(where, f"must be an array, got {type(value).__name__}")
        if value.ndim != len(shape) or any(n is not None and n != m
                                           for n, m in zip(shape, value.shape)):
            expected = tuple("*" if n is None else n for n in shape)
            self.fail(where, f"shape {value.shape}, expected {expected}")
        if not np.all(np.isfinite(value)):
            self.fail(where, "contains NaN or infinite values")
        return value.astype(np.float64)

    def stochastic(self, value, where):
        """Non-negative rows that sum to 1."""
        if np.any(value < 0) or not np.allclose(value.sum(axis=-1), 1.0, rtol=0,
                                                atol=_SUM_TOLERANCE):
            self.fail(where, "probabilities must be non-negative and sum to 1")


def _validate(state, path) -> dict:
    from workbench.recognition.hmm import TOPOLOGIES

    check = _Checker(path)
    check.dict(state, "file")
    if state.get("format") != FORMAT_NAME:
        check.fail("format", f"not a {FORMAT_NAME} file")
    version = state.get("version")
    if isinstance(version, bool) or version not in READABLE_VERSIONS:
        raise ModelFileError(f"{path}: recognizer file format version {_short(version)}; "
                             f"this workbench reads versions "
                             f"{', '.join(str(v) for v in READABLE_VERSIONS)} (train and save the "
                             "model again)")
    check.dict(state, "file", ("config", "random_state", "settings", "labels", "groups",
                               "thresholds", "pipeline", "templates"))
    check.text(state["config"], "config")
    check.integer(state["random_state"], "random_state", low=-2**63, high=2**63 - 1)
    settings = check.dict(state["settings"], "settings")
    for key, value in settings.items():
        if not (isinstance(key, str) and key.isidentifier() and len(key) <= 64):
            check.fail(f"settings[{_short(key)}]", "not a setting name")
        if not (value is None or type(value) in (bool, int, str)
                or (type(value) is float and math.isfinite(value))):
            check.fail(f"settings.{key}", f"must be a finite number, text, true/false or null, "
                       f"got {_short(value)}")
        if isinstance(value, str) and len(value) > 64:
            check.fail(f"settings.{key}", "text longer than 64 characters")
        if key in _SIZE_SETTINGS and value is not None:
            check.integer(value, f"settings.{key}", 0, LIMITS[_SIZE_SETTINGS[key]])
    labels = check.list(state["labels"], "labels", LIMITS["gestures"])
    if not labels:
        check.fail("labels", "no gestures")
    for index, label in enumerate(labels):
        check.text(label, f"labels[{index}]", LIMITS["label_chars"])
        if not is_valid_label(label):
            check.fail(f"labels[{index}]", "not a valid gesture name (letters, digits, _ - . and inner spaces, at most 64 characters)")
    if len(set(labels)) != len(labels):
        check.fail("labels", "a gesture is named twice")
    groups = check.dict(state["groups"], "groups")
    for key, value in groups.items():
        check.text(value, f"groups[{_short(key)}]", LIMITS["label_chars"])
    thresholds = check.dict(state["thresholds"], "thresholds", labels)
    for label in labels:
        check.number(thresholds[label], f"thresholds[{_short(label)}]")
    n_features = _validate_pipeline(check, state["pipeline"])
    # The kept samples (what learning from use retrains from): (n, d) arrays.
    samples = check.dict(state.get("samples"), "samples", labels)
    counts = check.dict(state.get("n_trained"), "n_trained", labels)
    for label in labels:
        kept = check.list(samples[label], f"samples[{_short(label)}]", LIMITS["templates"])
        if not kept:
            check.fail(f"samples[{_short(label)}]", "gesture has no sample")
        for index, array in enumerate(kept):
            check.array(array, f"samples[{_short(label)}][{index}]", (None, None))
        check.integer(counts[label], f"n_trained[{_short(label)}]", 1, len(kept))
    templates = check.dict(state["templates"], "templates", labels)
    for label in labels:
        entries = check.list(templates[label], f"templates[{_short(label)}]", LIMITS["templates"])
        if not entries:
            check.fail(f"templates[{_short(label)}]", "gesture has no model")
        for index, entry in enumerate(entries):
            where = f"templates[{_short(label)}][{index}]"
            check.dict(entry, where, ("members", "history", "parameters", "topology", "min_covar"))
            for k, member in enumerate(check.list(entry["members"], f"{where}.members",
                                                  LIMITS["templates"])):
                check.integer(member, f"{where}.members[{k}]", 0, 10**9)
            for k, value in enumerate(check.list(entry["history"], f"{where}.history",
                                                 LIMITS["history"])):
                check.number(value, f"{where}.history[{k}]")
            check.text(entry["topology"], f"{where}.topology", choices=TOPOLOGIES)
            check.number(entry["min_covar"], f"{where}.min_covar", low=0.0)
            _validate_hmm(check, entry["parameters"], f"{where}.parameters", n_features)
    return state


def _validate_pipeline(check, pipeline) -> int:
    """Checks the feature pipeline's state; returns its output width k."""
    check.dict(pipeline, "pipeline", ("n_frames", "n_components", "standardize", "normalize",
                                      "derivatives", "scale_mean", "scale_std", "pca_mean",
                                      "components", "explained_variance_ratio"))
    if pipeline["n_frames"] is not None:      # None: every gesture keeps its duration
        check.integer(pipeline["n_frames"], "pipeline.n_frames", 2, LIMITS["n_frames"])
    if "frame_step" in pipeline:
        check.integer(pipeline["frame_step"], "pipeline.frame_step", 1, LIMITS["n_frames"])
    if pipeline["n_components"] is not None:
        check.integer(pipeline["n_components"], "pipeline.n_components", 1, LIMITS["n_features"])
    check.boolean(pipeline["standardize"], "pipeline.standardize")
    check.boolean(pipeline["derivatives"], "pipeline.derivatives")
    check.text(pipeline["normalize"], "pipeline.normalize")
    components = pipeline["components"]
    if isinstance(components, np.ndarray) and components.ndim == 1:
        components = components[None]  # one component kept
    components = check.array(components, "pipeline.components", (None, None))
    k, width = components.shape
    if not 1 <= k <= LIMITS["n_features"] or not 1 <= width <= LIMITS["n_features"]:
        check.fail("pipeline.components", f"shape {components.shape} outside 1..{LIMITS['n_features']}")
    if pipeline["derivatives"] and width % 2:
        check.fail("pipeline.components", "an odd width, but derivatives double the features")
    for name in ("scale_mean", "scale_std", "pca_mean"):
        check.array(pipeline[name], f"pipeline.{name}", (width,))
    if np.any(pipeline["scale_std"] <= 0):
        check.fail("pipeline.scale_std", "standard deviations must be positive")
    check.array(pipeline["explained_variance_ratio"], "pipeline.explained_variance_ratio", (k,))
    return k


def _validate_hmm(check, parameters, where, n_features):
    check.dict(parameters, where, ("startprob", "transmat", "weights", "means", "covars"))
    means = parameters["means"]
    if not isinstance(means, np.ndarray) or means.ndim != 3:
        check.fail(f"{where}.means", "must be an array of shape (n_states, n_mix, n_features)")
    S, M, d = means.shape
    if not (1 <= S <= LIMITS["n_states"] and 1 <= M <= LIMITS["n_mix"]):
        check.fail(f"{where}.means", f"{S} states x {M} mixtures: outside the limits "
                   f"{LIMITS['n_states']} x {LIMITS['n_mix']}")
    if d != n_features:
        check.fail(f"{where}.means", f"{d} features, the feature pipeline gives {n_features}")
    check.array(means, f"{where}.means", (S, M, d))
    startprob = check.array(parameters["startprob"], f"{where}.startprob", (S,))
    transmat = check.array(parameters["transmat"], f"{where}.transmat", (S, S))
    weights = check.array(parameters["weights"], f"{where}.weights", (S, M))
    check.stochastic(startprob, f"{where}.startprob")
    check.stochastic(transmat, f"{where}.transmat")
    check.stochastic(weights, f"{where}.weights")
    covars = parameters["covars"]
    full = isinstance(covars, np.ndarray) and covars.ndim == 4
    covars = check.array(covars, f"{where}.covars", (S, M, d, d) if full else (S, M, d))
    if not full:
        if np.any(covars <= 0):
            check.fail(f"{where}.covars", "variances must be positive")
        return
    if not np.allclose(covars, np.swapaxes(covars, -1, -2), rtol=1e-9, atol=1e-12):
        check.fail(f"{where}.covars", "covariance matrices must be symmetric")
    try:
        np.linalg.cholesky(covars)
    except np.linalg.LinAlgError:
        check.fail(f"{where}.covars", "covariance matrices must be positive definite")
