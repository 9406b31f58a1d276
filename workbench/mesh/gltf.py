"""glTF 2.0 binary (.glb) export of the deformed character, and its validation.

Written with ``struct`` and ``json`` (why: docs/design.md). The Khronos glTF
validator (npm ``gltf-validator``, an optional node tool: ``make node-tools`` in
a checkout, ``workbench node-tools`` after a pip install) checks what is written.

What the file holds (units: meters, Y up, as glTF wants)
---------------------------------------------------------
- one node per segment under a root node ``character``; each segment node's
  mesh is the segment in its local frame (see ``workbench.mesh.character``)
  with two morph targets (``length``: the distal half moved by one rest length
  along the bone; ``girth``: one MS unit along the normals' xz part),
- one animation ``exaggeration``: per segment node a translation and a
  rotation track and a weights track (two weights per keyframe), linear,
- a perspective camera node when ``camera`` is given (``position``, ``target``,
  ``up`` in the result's file units, ``fov_deg``).
"""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np

from workbench.mesh.animation import keyframes
from workbench.mesh.character import Character, build_character
from workbench.mesh.deform import DEFAULT_EXPANSION, deform, morph_targets
from workbench.motion.rotations import look_at_quaternion
from workbench.resources import node_package, node_tools_hint

__all__ = ["export_glb", "glb_document", "read_glb", "read_accessor", "validate_glb", "look_at_quaternion",
           "validation_summary", "validator_missing", "ValidatorUnavailable", "GLB_MAGIC"]

GLB_MAGIC = 0x46546C67  # "glTF"
_JSON, _BIN = 0x4E4F534A, 0x004E4942
_FLOAT, _USHORT, _UINT = 5126, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_TYPES = {1: "SCALAR", 3: "VEC3", 4: "VEC4"}
RUNNER = Path(__file__).with_name("validate_gltf.js")


class ValidatorUnavailable(OSError):
    """node or the gltf-validator package is missing."""


class _Buffer:
    """The binary chunk being built: bufferViews and accessors over one buffer."""

    def __init__(self):
        self.chunks, self.size = [], 0
        self.views, self.accessors = [], []

    def add(self, array, *, target=None, min_max=False, component=None) -> int:
        array = np.ascontiguousarray(array)
        if component is None:
            component = _FLOAT
        dtype = {_FLOAT: "<f4", _USHORT: "<u2", _UINT: "<u4"}[component]
        array = np.ascontiguousarray(array.astype(dtype))
        if not np.all(np.isfinite(array)):
            raise ValueError("glTF export: non-finite values in an accessor")
        width = 1 if array.ndim == 1 else array.shape[-1]
        count = array.shape[0]
        data = array.tobytes()
        pad = (-self.size) % 4
        if pad:
            self.chunks.append(b"\0" * pad)
            self.size += pad
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.chunks.append(data)
        self.size += len(data)
        self.views.append(view)
        accessor = {"bufferView": len(self.views) - 1, "componentType": component,
                    "count": int(count), "type": _TYPES[width]}
        if min_max:
            flat = array.reshape(count, width)
            cast = float if component == _FLOAT else int
            accessor["min"] = [cast(v) for v in flat.min(axis=0)]
            accessor["max"] = [cast(v) for v in flat.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def bytes(self) -> bytes:
        data = b"".join(self.chunks)
        return data + b"\0" * ((-len(data)) % 4)


def _camera_fields(camera) -> tuple:
    try:
        return (np.asarray(camera.position, dtype=float), np.asarray(camera.target, dtype=float),
                np.asarray(camera.up, dtype=float), float(camera.fov_deg))
    except AttributeError:
        pass
    try:
        return (np.asarray(camera["position"], dtype=float), np.asarray(camera["target"], dtype=float),
                np.asarray(camera["up"], dtype=float), float(camera["fov_deg"]))
    except (KeyError, TypeError) as exc:
        raise ValueError("camera must have position, target, up and fov_deg") from exc


def glb_document(deformed, *, camera=None, frames=None, name: str = "character",
                 extras: dict | None = None) -> tuple[dict, bytes]:
    """The glTF JSON document and binary chunk of a deformation.

    Parameters
    ----------
    deformed : DeformedFrames
    camera : object or dict with position, target, up (file units) and fov_deg, optional
    frames : index array, optional
        The keyframes to write (all frames by default); must be increasing.
    extras : dict, optional
        More entries for the document's ``extras`` (JSON values).
    """
    character = deformed.character
    scale = character.unit_scale
    morph = morph_targets(character, deformed)
    keys = np.arange(deformed.n_frames) if frames is None else np.asarray(frames, dtype=np.int64)
    if keys.ndim != 1 or len(keys) == 0 or np.any(np.diff(keys) <= 0):
        raise ValueError("frames must be a non-empty increasing sequence of frame indices")
    times = keys * deformed.frame_time
    translations = deformed.translations[keys] * scale
    quaternions = deformed.quaternions()[keys]
    weights = morph.weights[keys]
    buf = _Buffer()
    faces = character.faces
    index_type = _USHORT if character.vertices.shape[1] < 65535 else _UINT
    material = {"name": "skin", "pbrMetallicRoughness": {
        "baseColorFactor": [0.30, 0.67, 0.97, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.55}}
    meshes, nodes = [], []
    for k, segment in enumerate(character.segments):
        position = buf.add(segment.vertices * scale, target=_ARRAY_BUFFER, min_max=True)
        normal = buf.add(segment.normals, target=_ARRAY_BUFFER)
        indices = buf.add(faces.reshape(-1), target=_ELEMENT_ARRAY_BUFFER, component=index_type)
        targets = [{"POSITION": buf.add(morph.length[k] * scale, target=_ARRAY_BUFFER, min_max=True)},
                   {"POSITION": buf.add(morph.girth[k] * scale, target=_ARRAY_BUFFER, min_max=True)}]
        meshes.append({"name": segment.name, "primitives": [{
            "attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices,
            "material": 0, "mode": 4, "targets": targets}],
            "extras": {"targetNames": ["length", "girth"]}})
        nodes.append({"name": segment.name, "mesh": k,
                      "translation": [float(v) for v in np.float32(translations[0, k])],
                      "rotation": [float(v) for v in np.float32(quaternions[0, k])],
                      "weights": [float(v) for v in np.float32(weights[0, k])]})
    time_accessor = buf.add(times, min_max=True)
    samplers, channels = [], []
    for k in range(len(character.segments)):
        q = quaternions[:, k].astype(np.float32)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        for path, values in (("translation", translations[:, k]), ("rotation", q),
                             ("weights", weights[:, k].reshape(-1))):
            samplers.append({"input": time_accessor, "output": buf.add(values),
                             "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": k, "path": path}})
    root = {"name": name, "children": list(range(len(nodes)))}
    nodes.append(root)
    scene_nodes = [len(nodes) - 1]
    doc = {
        "asset": {"version": "2.0", "generator": "cartoon-motion workbench (workbench.mesh.gltf)"},
        "scene": 0, "scenes": [{"name": name, "nodes": scene_nodes}], "nodes": nodes,
        "meshes": meshes, "materials": [material],
        "animations": [{"name": "exaggeration", "samplers": samplers, "channels": channels}],
        "extras": {"group": deformed.group, "magnitude": deformed.magnitude,
                   "expansion": deformed.expansion, "ms_unit_m": deformed.ms_unit * scale,
                   "frame_time": deformed.frame_time, **(extras or {})},
    }
    if camera is not None:
        position, target, up, fov = _camera_fields(camera)
        if not 0 < fov < 180:
            raise ValueError(f"camera fov_deg must be in (0, 180), got {fov}")
        distance = float(np.linalg.norm(position - target)) * scale
        doc["cameras"] = [{"name": "camera", "type": "perspective", "perspective": {
            "yfov": float(np.deg2rad(fov)), "znear": max(distance * 1e-3, 1e-3),
            "zfar": max(distance * 100.0, 10.0)}}]
        nodes.append({"name": "camera", "camera": 0,
                      "translation": [float(v) for v in position * scale],
                      "rotation": [float(v) for v in look_at_quaternion(position, target, up)]})
        scene_nodes.append(len(nodes) - 1)
    doc["accessors"] = buf.accessors
    doc["bufferViews"] = buf.views
    data = buf.bytes()
    doc["buffers"] = [{"byteLength": len(data)}]
    return doc, data


def _write_glb(path: Path, doc: dict, data: bytes) -> None:
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * ((-len(text)) % 4)
    total = 12 + 8 + len(text) + 8 + len(data)
    from workbench.storage import atomic_output

    with atomic_output(path, what="glTF file") as out:
        out.write(struct.pack("<III", GLB_MAGIC, 2, total))
        out.write(struct.pack("<II", len(text), _JSON))
        out.write(text)
        out.write(struct.pack("<II", len(data), _BIN))
        out.write(data)


def export_glb(path, result, body_map, character, expansion: float = DEFAULT_EXPANSION,
               camera=None, *, max_fps: float | None = None, swellings=None,
               extras: dict | None = None) -> Path:
    """Write the exaggerated, deformed character as a binary glTF 2.0 file.

    Parameters
    ----------
    path : str or Path
    result : ExaggerationResult
        ``positions``/``original`` (F, P, 3) in file units, ``fade`` (F,), ``frame_time``,
        ``order`` (group, magnitude).
    body_map : BodyMap
    character : Character or float
        The character, or the unit scale (meters per file unit): the character is
        then built from the first original frame.
    expansion : float
        The expansion factor F of the mesh scale.
    camera : CameraPlacement-like, optional
    max_fps : float, optional
        Keep about this many keyframes per second (all frames by default).
    swellings : sequence of (group, magnitude, fade), optional
        Every order of a performance, each swelling its own group (``deform``).
    extras : dict, optional
        More entries for the document's ``extras`` (for example the orders).
    """
    path = Path(path)
    if not isinstance(character, Character):
        character = build_character(None, body_map, np.asarray(result.original)[0],
                                    unit_scale=float(character))
    deformed = deform(character, result, body_map, expansion, swellings=swellings)
    frames = None
    if max_fps is not None:
        frames = keyframes(deformed.n_frames, deformed.frame_time, max_fps)
    doc, data = glb_document(deformed, camera=camera, frames=frames, extras=extras)
    _write_glb(path, doc, data)
    return path


def read_glb(path) -> tuple[dict, bytes]:
    """The JSON document and binary chunk of a .glb file (for checks and viewers)."""
    raw = Path(path).read_bytes()
    if len(raw) < 20:
        raise ValueError(f"{path}: too short for a GLB file ({len(raw)} bytes)")
    magic, version, total = struct.unpack_from("<III", raw, 0)
    if magic != GLB_MAGIC or version != 2:
        raise ValueError(f"{path}: not a glTF 2.0 binary file (magic {magic:#x}, version {version})")
    if total != len(raw):
        raise ValueError(f"{path}: header says {total} bytes, file has {len(raw)}")
    length, kind = struct.unpack_from("<II", raw, 12)
    if kind != _JSON:
        raise ValueError(f"{path}: first chunk is not JSON")
    doc = json.loads(raw[20:20 + length])
    offset, data = 20 + length, b""
    if offset < len(raw):
        blength, bkind = struct.unpack_from("<II", raw, offset)
        if bkind != _BIN:
            raise ValueError(f"{path}: second chunk is not BIN")
        data = raw[offset + 8:offset + 8 + blength]
    return doc, data


def read_accessor(doc: dict, data: bytes, index: int) -> np.ndarray:
    """Accessor ``index`` of a document this module wrote: (count,) or (count, width)."""
    accessor = doc["accessors"][index]
    view = doc["bufferViews"][accessor["bufferView"]]
    dtype = {_FLOAT: "<f4", _USHORT: "<u2", _UINT: "<u4"}[accessor["componentType"]]
    width = {v: k for k, v in _TYPES.items()}[accessor["type"]]
    offset = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
    raw = np.frombuffer(data, dtype=dtype, count=accessor["count"] * width, offset=offset)
    return raw.reshape(accessor["count"], width) if width > 1 else raw


def validate_glb(path, *, node: str | None = None, validator_dir=None, timeout: float = 120.0
                 ) -> dict:
    """Run the Khronos glTF validator on a file and return its report.

    The report is the validator's JSON (``issues`` holds ``numErrors``,
    ``numWarnings``, ``numInfos``, ``numHints`` and ``messages``).

    Raises
    ------
    ValidatorUnavailable
        When node or the validator package is missing (its message says what to run).
    """
    node = node or shutil.which("node")
    if validator_dir is None:
        validator_dir = node_package("gltf-validator")
    missing = _missing(node, None if validator_dir is None else Path(validator_dir))
    if missing:
        raise ValidatorUnavailable(missing)
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such glTF file: {path}")
    proc = subprocess.run([node, str(RUNNER), str(path), str(validator_dir)],
                          capture_output=True, text=True, timeout=timeout, check=False)
    if proc.returncode != 0:
        raise ValueError(f"glTF validator failed on {path}: {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def _missing(node, validator_dir) -> str | None:
    if node is None:
        return f"the glTF validator needs Node.js, which is not installed: {node_tools_hint()}"
    if validator_dir is None or not (validator_dir / "package.json").exists():
        where = "" if validator_dir is None else f" at {validator_dir}"
        return f"the glTF validator is not installed{where}: {node_tools_hint()}"
    return None


def validator_missing() -> str | None:
    """Why the glTF validator cannot run here, in plain words with what to run; None when it can."""
    return _missing(shutil.which("node"), node_package("gltf-validator"))


def validation_summary(path) -> str:
    """One line on the validator's verdict on ``path``, or on why it could not check the file.

    For notebooks and the app: a missing validator is said in words, not raised.
    """
    path = Path(path)
    missing = validator_missing()
    if missing:
        return f"{path.name} was written but not checked: {missing}"
    issues = validate_glb(path)["issues"]
    return f"{path.name}: {issues['numErrors']} errors, {issues['numWarnings']} warnings from the glTF validator"
