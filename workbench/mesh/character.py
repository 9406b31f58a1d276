"""The paper's character (section 5.2): one closed mesh per body part, 16 in all.

Each segment is a superellipsoid of revolution with an elliptic cross-section
spanning its proximal and distal joints. It is built by hand (a few lines of
numpy) because the paper's deformation needs a property no mesh library
guarantees: the y component of every vertex normal is positive on the proximal
half of the mesh and negative on the distal half.

Local frame of a segment (file units)
-------------------------------------
origin      the proximal joint
x           the width axis
z           the height axis (x, y, z right-handed)
y           the length axis. The bone runs from the proximal joint at the origin
            to the distal joint at (0, -L, 0): +y points from the distal joint
            back to the proximal one. With outward normals this is the only
            orientation in which N_y > 0 on the proximal half and N_y < 0 on the
            distal half, as the paper states (a limb "hangs" from its proximal
            joint, as in a rest pose).

Glossary (shapes)
-----------------
S = 16 segments (``SEGMENT_NAMES`` order), V vertices per segment (the same
tessellation for all), T triangles per segment, J skeleton points.

SegmentMesh.vertices (V, 3), normals (V, 3) unit, faces (T, 3) counter-clockwise
seen from outside; Character.vertices (S, V, 3), normals (S, V, 3), distal (S, V)
bool: the distal half (N_y < 0), rest_lengths (S,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.motion.bodymap import SEGMENT_NAMES

__all__ = [
    "SegmentMesh", "Character", "build_character", "segment_mesh", "PROFILE_EXPONENT",
    "N_RINGS", "N_AROUND", "SIZES", "NOMINAL_LENGTHS", "segment_ends", "body_frame",
    "character_for_motion",
]

#: exponent p of the length profile r(u) = (1 - |u|^p)^(1/p): 2 is an ellipsoid,
#: larger values give flatter, more limb-like sides with rounded ends
PROFILE_EXPONENT = 3.0
#: flatter ends for the trunk, so its three parts meet over their width, and a
#: rounder head
EXPONENTS = {"pelvis": 5.0, "abdomen": 5.0, "chest": 5.0, "head": 2.5}
#: rings of vertices between the two poles (even, so no ring lies on the middle
#: of the segment, where N_y would be exactly 0)
N_RINGS = 16
#: vertices around each ring
N_AROUND = 20

#: Nominal cross-section of each part as fractions of the character's height:
#: (width along x, height along z, width / bone length or None). Limbs take
#: ``ratio * bone length`` clamped to [0.6, 1.6] x the nominal width, so long or
#: short bones give proportionate meshes; the trunk and head, whose bone lengths
#: depend on the rig far more than on the body, take the nominal size, the chest
#: widened up to 1.6 x to reach the shoulder joints and the pelvis the hip joints.
SIZES = {
    "pelvis": (0.19, 0.12, None),
    "abdomen": (0.16, 0.11, None),
    "chest": (0.20, 0.12, None),
    "head": (0.11, 0.13, None),
    "upper_arm": (0.055, 0.055, 0.32),
    "forearm": (0.045, 0.045, 0.30),
    "hand": (0.055, 0.028, 0.55),
    "thigh": (0.085, 0.085, 0.35),
    "shin": (0.060, 0.060, 0.27),
    "foot": (0.055, 0.045, 0.40),
}


#: Length of a segment that has to continue its parent bone (its distal End Site
#: has a zero OFFSET), as a fraction of the character's height
NOMINAL_LENGTHS = {"hand": 0.10, "head": 0.13, "foot": 0.12}


@dataclass(frozen=True, eq=False)
class SegmentMesh:
    """One body part's mesh in its local frame (see the module docstring).

    Attributes
    ----------
    name : str
        One of ``SEGMENT_NAMES``.
    vertices : array, shape (V, 3), file units
    normals : array, shape (V, 3), unit length, outward
    faces : array of uint32, shape (T, 3), counter-clockwise seen from outside
    rest_length : float
        Distance between the proximal and distal joints in the rest pose.
    width, height : float
        Extent of the cross-section along x and z.
    """

    name: str
    vertices: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    rest_length: float
    width: float
    height: float

    @property
    def distal(self) -> np.ndarray:
        """(V,) bool: the distal half, found as the paper does, by N_y < 0."""
        return self.normals[:, 1] < 0


@dataclass(frozen=True, eq=False)
class Character:
    """The 16 segment meshes and what deformation needs of the skeleton.

    Attributes
    ----------
    segments : tuple of SegmentMesh, length S, in ``SEGMENT_NAMES`` order
    proximal, distal : arrays of int, shape (S,)
        Point indices of each segment's joints (from the body map).
    parents : array of int, shape (J,) or None
        The skeleton's parents (for the hierarchy index of the mesh scale).
    rest_rotations : array, shape (S, 3, 3)
        World rotation of each local frame in the rest pose (columns x, y, z).
    hips : tuple (left, right) of point indices
        The thighs' proximal joints; they fix the body's facing each frame.
    rest_body : array, shape (3, 3)
        The body's facing in the rest pose (``body_frame`` of the rest hips).
    height : float
        The character's height in the rest pose, file units.
    unit_scale : float
        Meters per file unit.
    extend_from : array of int, shape (S,)
        -1, or for a segment whose joints coincide (a zero End Site) the point
        before its proximal joint, whose bone it continues (``segment_ends``).
    extend_ratio : array, shape (S,)
        That segment's length as a fraction of the bone it continues.
    """

    segments: tuple
    proximal: np.ndarray
    distal: np.ndarray
    parents: np.ndarray | None
    rest_rotations: np.ndarray
    hips: tuple
    rest_body: np.ndarray
    height: float
    unit_scale: float
    extend_from: np.ndarray
    extend_ratio: np.ndarray

    @property
    def names(self) -> tuple:
        return tuple(s.name for s in self.segments)

    @property
    def vertices(self) -> np.ndarray:
        """(S, V, 3) rest vertices in each local frame."""
        return np.stack([s.vertices for s in self.segments])

    @property
    def normals(self) -> np.ndarray:
        """(S, V, 3)."""
        return np.stack([s.normals for s in self.segments])

    @property
    def faces(self) -> np.ndarray:
        """(T, 3): the tessellation shared by every segment."""
        return self.segments[0].faces

    @property
    def distal_mask(self) -> np.ndarray:
        """(S, V) bool: vertices of each distal half."""
        return np.stack([s.distal for s in self.segments])

    @property
    def rest_lengths(self) -> np.ndarray:
        """(S,)."""
        return np.array([s.rest_length for s in self.segments])

    def segment(self, name: str) -> SegmentMesh:
        try:
            return self.segments[self.names.index(name)]
        except ValueError:
            raise KeyError(f"no segment named {name!r}; the segments are {SEGMENT_NAMES}") from None


def _faces(n_rings: int, n_around: int) -> np.ndarray:
    """Triangles of a closed tube: pole 0, rings 1..n_rings, pole 1 + n_rings * n_around.

    Vertex order: index 0 the proximal pole (y = 0), then ring k (k = 0 nearest
    the proximal pole) at 1 + k * n_around + j, then the distal pole last.
    """
    j = np.arange(n_around)
    j1 = (j + 1) % n_around
    last = 1 + n_rings * n_around
    tris = []
    # Around a ring the angle grows from +x towards +z. Seen from the proximal pole
    # (+y side, looking down -y) x->z is clockwise, so the cap fans run (pole, j1, j).
    tris.append(np.stack([np.zeros(n_around, int), 1 + j1, 1 + j], axis=1))
    for k in range(n_rings - 1):
        a, b = 1 + k * n_around + j, 1 + k * n_around + j1
        c, d = a + n_around, b + n_around
        tris.append(np.stack([a, b, c], axis=1))
        tris.append(np.stack([b, d, c], axis=1))
    base = 1 + (n_rings - 1) * n_around
    tris.append(np.stack([np.full(n_around, last), base + j, base + j1], axis=1))
    return np.concatenate(tris).astype(np.uint32)


def segment_mesh(name: str, length: float, width: float, height: float, *,
                 exponent: float = PROFILE_EXPONENT, n_rings: int = N_RINGS,
                 n_around: int = N_AROUND) -> SegmentMesh:
    """A closed superellipsoid of revolution from (0, 0, 0) to (0, -length, 0).

    The surface is the zero set of f = r^p + |u|^p - 1, with
    r^2 = (x / a)^2 + (z / b)^2, a = width / 2, b = height / 2 and
    u = -(2 y / length + 1) in [-1, 1] (u = -1 at the proximal joint); the
    normals are the normalized gradient of f, so N_y has the sign of -u.
    """
    if length <= 0 or width <= 0 or height <= 0:
        raise ValueError(f"segment {name!r}: length, width and height must be > 0 "
                         f"(got {length}, {width}, {height})")
    if n_rings % 2:
        raise ValueError(f"segment {name!r}: n_rings must be even (got {n_rings})")
    p = float(exponent)
    a, b = width / 2.0, height / 2.0
    u = -np.cos(np.pi * np.arange(1, n_rings + 1) / (n_rings + 1))  # dense near the ends
    r = (1.0 - np.abs(u) ** p) ** (1.0 / p)
    theta = 2.0 * np.pi * np.arange(n_around) / n_around
    cos, sin = np.cos(theta)[None, :], np.sin(theta)[None, :]
    ring_y = -(u + 1.0) * length / 2.0
    x = a * r[:, None] * cos
    z = b * r[:, None] * sin
    y = np.broadcast_to(ring_y[:, None], x.shape)
    nx = r[:, None] ** (p - 1) * cos / a
    nz = r[:, None] ** (p - 1) * sin / b
    ny = np.broadcast_to((-np.sign(u) * np.abs(u) ** (p - 1) * 2.0 / length)[:, None], x.shape)
    ring_v = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    ring_n = np.stack([nx, ny, nz], axis=-1).reshape(-1, 3)
    vertices = np.concatenate([[[0.0, 0.0, 0.0]], ring_v, [[0.0, -length, 0.0]]])
    normals = np.concatenate([[[0.0, 1.0, 0.0]], ring_n, [[0.0, -1.0, 0.0]]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return SegmentMesh(name=name, vertices=vertices, normals=normals,
                       faces=_faces(n_rings, n_around), rest_length=float(length),
                       width=float(width), height=float(height))


def _kind(name: str) -> str:
    for side in ("left_", "right_"):
        if name.startswith(side):
            name = name[len(side):]
    return name


def _unit(v: np.ndarray, fallback) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 1e-12 else np.asarray(fallback, dtype=np.float64)


def body_frame(left_hip: np.ndarray, right_hip: np.ndarray) -> np.ndarray:
    """The body's facing from the hips, world up being +y (BVH convention).

    Parameters
    ----------
    left_hip, right_hip : arrays, shape (..., 3)

    Returns
    -------
    array, shape (..., 3, 3): columns (side, up, side x up), a right-handed frame;
    side is the horizontal direction from the left hip to the right hip.
    """
    side = np.asarray(right_hip, dtype=np.float64) - np.asarray(left_hip, dtype=np.float64)
    side = side * np.array([1.0, 0.0, 1.0])
    norm = np.linalg.norm(side, axis=-1, keepdims=True)
    right = np.where(norm > 1e-9, side / np.maximum(norm, 1e-300), np.array([1.0, 0.0, 0.0]))
    up = np.broadcast_to(np.array([0.0, 1.0, 0.0]), right.shape)
    forward = np.cross(right, up)
    return np.stack([right, up, forward], axis=-1)


def build_character(skeleton, body_map, rest_positions, unit_scale: float = 1.0) -> Character:
    """The paper's 16-segment character sized from a skeleton's rest pose.

    Parameters
    ----------
    skeleton : Skeleton or None
        Gives the hierarchy for the mesh scale's index; None falls back to the
        body map's chains.
    body_map : BodyMap
        ``segments`` name -> Segment(proximal, distal) for all 16 names.
    rest_positions : array, shape (J, 3), file units
        The pose the meshes are built in and the twist of each segment is measured
        from: ``kinematics.rest_positions`` for rigs whose zero pose stands (CMU), a
        frame of the clip for rigs whose zero pose is not a body (Bandai Namco: all
        bones along X); ``character_for_motion`` takes the first frame.
    unit_scale : float
        Meters per file unit.
    """
    rest = np.asarray(rest_positions, dtype=np.float64)
    if rest.ndim != 2 or rest.shape[1] != 3:
        raise ValueError(f"rest_positions must have shape (J, 3), got {rest.shape}")
    missing = [n for n in SEGMENT_NAMES if n not in body_map.segments]
    if missing:
        raise ValueError(f"body map has no segment(s) {missing}")
    height = float(np.ptp(rest[:, 1]))
    if height <= 0:
        height = float(np.ptp(rest, axis=0).max())
    if height <= 0:
        raise ValueError("rest_positions: all points coincide; cannot size the character")
    hips = (int(body_map.segments["left_thigh"].proximal),
            int(body_map.segments["right_thigh"].proximal))
    frame0 = body_frame(rest[hips[0]], rest[hips[1]])
    right0, forward0 = frame0[:, 0], frame0[:, 2]
    shoulders = np.linalg.norm(rest[body_map.segments["left_upper_arm"].proximal]
                               - rest[body_map.segments["right_upper_arm"].proximal])
    hip_span = np.linalg.norm(rest[hips[0]] - rest[hips[1]])
    thigh = SIZES["thigh"][0] * height
    spans = {"chest": 0.9 * shoulders, "pelvis": hip_span + thigh,
             "abdomen": 0.5 * (0.9 * shoulders + hip_span + thigh) * 0.9}
    segments, rotations, prox, dist, extend_from, extend_ratio = [], [], [], [], [], []
    for name in SEGMENT_NAMES:
        seg = body_map.segments[name]
        for index in (seg.proximal, seg.distal):
            if not 0 <= int(index) < len(rest):
                raise ValueError(f"body map segment {name!r}: point {index} is outside "
                                 f"the {len(rest)} rest positions")
        bone = rest[seg.distal] - rest[seg.proximal]
        length = float(np.linalg.norm(bone))
        before, ratio_ext = -1, 0.0
        if length < 1e-6 * height:
            # An End Site with a zero OFFSET: continue the bone that ends at the proximal joint.
            before = _point_before(int(seg.proximal), skeleton, body_map)
            previous = rest[seg.proximal] - rest[before]
            if before < 0 or np.linalg.norm(previous) < 1e-6 * height:
                raise ValueError(f"body map segment {name!r}: its joints coincide in the rest pose "
                                 "and no bone leads to its proximal joint")
            length = NOMINAL_LENGTHS.get(_kind(name), 0.08) * height
            ratio_ext = length / float(np.linalg.norm(previous))
            bone = previous * ratio_ext
        w_frac, h_frac, ratio = SIZES[_kind(name)]
        width, depth = w_frac * height, h_frac * height
        if ratio is not None:
            scale = np.clip(ratio * length / width, 0.6, 1.6)
        else:  # the trunk reaches the shoulders and the hips
            scale = np.clip(spans.get(name, width) / width, 1.0, 1.6)
        width, depth = width * scale, depth * scale
        segments.append(segment_mesh(name, length, width, depth,
                                     exponent=EXPONENTS.get(_kind(name), PROFILE_EXPONENT)))
        y_axis = -bone / length
        candidate = min((right0, forward0), key=lambda c: abs(float(c @ y_axis)))
        x_axis = _unit(candidate - (candidate @ y_axis) * y_axis, [1.0, 0.0, 0.0])
        z_axis = np.cross(x_axis, y_axis)
        rotations.append(np.stack([x_axis, y_axis, z_axis], axis=1))
        prox.append(int(seg.proximal))
        dist.append(int(seg.distal))
        extend_from.append(before)
        extend_ratio.append(ratio_ext)
    parents = None if skeleton is None else np.asarray(skeleton.parents, dtype=np.int64)
    return Character(segments=tuple(segments), proximal=np.array(prox), distal=np.array(dist),
                     parents=parents, rest_rotations=np.stack(rotations), hips=hips,
                     rest_body=frame0, height=height, unit_scale=float(unit_scale),
                     extend_from=np.array(extend_from), extend_ratio=np.array(extend_ratio))


def _point_before(point: int, skeleton, body_map) -> int:
    """The point before ``point`` on the way to the root: its skeleton parent, or
    without a skeleton the proximal joint of a segment ending at ``point``."""
    if skeleton is not None:
        return int(np.asarray(skeleton.parents)[point])
    for seg in body_map.segments.values():
        if int(seg.distal) == point and int(seg.proximal) != point:
            return int(seg.proximal)
    return -1


def segment_ends(character: Character, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The proximal and distal ends of every segment in every frame.

    A segment whose distal point coincides with its proximal one (an End Site
    with a zero OFFSET) continues the bone before it: its distal end is
    ``p + extend_ratio * (p - q)``, q the point before its proximal joint p.

    Parameters
    ----------
    positions : array, shape (F, P, 3)

    Returns
    -------
    proximal, distal : arrays, shape (F, S, 3)
    """
    prox = positions[:, character.proximal]
    dist = positions[:, character.distal]
    ext = np.flatnonzero(character.extend_from >= 0)
    if ext.size:
        dist = dist.copy()
        before = positions[:, character.extend_from[ext]]
        dist[:, ext] = prox[:, ext] + character.extend_ratio[ext][None, :, None] * (prox[:, ext] - before)
    return prox, dist


def character_for_motion(motion, body_map, positions=None) -> Character:
    """The character of a clip, built in its first frame.

    Parameters
    ----------
    motion : Motion
    body_map : BodyMap
    positions : array, shape (F, P, 3), optional
        Forward kinematics of ``motion`` when already computed.
    """
    if positions is None:
        from workbench.motion.kinematics import forward_kinematics

        positions = forward_kinematics(motion)
    return build_character(motion.skeleton, body_map, np.asarray(positions)[0], motion.unit_scale)
