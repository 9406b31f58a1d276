"""Automatic camera (paper section 6.2) and the classic views.

For the joints of the selected group, each link (J_n -> J_{n+1}, a parent and
its child along one of the group's chains) and each pair of consecutive frames
(t, t + 1) of the window give two cross products

    U_nt = (J_{n+1,t} - J_{n,t}) x (J_{n+1,t+1} - J_{n,t})
    V_nt = (J_{n+1,t+1} - J_{n,t}) x (J_{n,t+1} - J_{n,t})

which are normal to the small surfaces the link sweeps. ``S = sum U/|U| +
V/|V|`` (``weighted=True`` drops the normalizations: big links and fast
motions count more) and the view direction is ``D = -S/|S|``. The center of
view ``CV`` is the mean position of the group's center joint (the elbow for an
arm, the knee for a leg: ``LimbGroup.center``) over the window, and the camera
sits at ``CV - distance * D`` looking along ``D``.

The formula runs on arrays of shape (F, P, 3) (why it is written here, and why
the default side: docs/design.md). Choices the paper leaves open, made here:

* Terms whose cross product is ~0 are skipped: a term counts when it is larger
  than the cross product of a link a tenth of the character's height long whose
  end moves at ``min_speed`` character heights per second (0.005, about 1 cm/s)
  perpendicular to it. Links shared by several chains count once.
* A limb swinging back and forth sweeps the same plane with normals of both
  signs, and the signed sum cancels. When ``|S|`` is under 5 % of the sum of the
  term lengths the direction is taken instead as the principal axis of the
  terms (the eigenvector of ``sum u u^T`` with the largest eigenvalue), which is
  the normal of the plane whatever the sign of each term; ``how`` says so. Its
  sign is the one against the small sum S, or, when S lies exactly across the
  axis (a perfectly symmetric swing), the one that makes the axis's largest
  component positive: never the eigensolver's arbitrary sign.
* No motion at all (every term skipped, or a window of fewer than two frames):
  the fallback is the front view, the camera in front of the character looking
  at CV (``how`` starts with ``"fallback"``).
* Sign (which side of the motion plane): the paper does not discuss it. With
  ``side="paper"`` the sign of D = -S/|S| is kept as the sum gives it. With
  ``side="facing"`` (the default) the camera is put on the side the character faces when ``|D . front| >= 0.2``;
  otherwise above the character when ``|D . up| >= 0.2``; otherwise (the normal
  is along the character's left-right axis) on the side of the group's center
  relative to the body's center (a right arm is seen from the right); and if
  that is also undecided, the paper's sign of S is kept. ``how`` names the rule.
* Whatever the ``"facing"`` rule, a camera that would sit below the character's lowest
  point (under the floor) is flipped to the other side when that one is not.
* The character's front is ``left x up``, with ``left`` the horizontal vector
  from the right hip to the left hip (shoulders when there are no hips) of a
  BodyMap, averaged over the window; BVH is right-handed, so with Y up and the
  left at +X the front is +Z. Without a body map and without ``front=`` the
  front is +Z (Z-up data: -Y), the BVH rest-pose convention.
* The default distance frames the whole character: ``1.3 * H / (2 tan(fov/2))``
  with H the character's median height over the window.

Positions are in file units; the placement is in the same units
(``unit_scale`` meters per unit is recorded with it).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from workbench.checks import check_positions, check_up_axis

FORMAT = "workbench-camera"
VERSION = 1
DEFAULT_FOV_DEG = 40.0
CANCEL_RATIO = 0.05
#: which side of the motion plane the camera takes: "facing" (the side the
#: character faces, and the other rules of the module docstring) or "paper"
#: (D = -S/|S| exactly as the sum gives it)
CAMERA_SIDES = ("facing", "paper")
DEFAULT_CAMERA_SIDE = "facing"
SIGN_THRESHOLD = 0.2


@dataclass(frozen=True, eq=False)
class CameraPlacement:
    """A camera: where it is, what it looks at, which way is up.

    position : (3,)   camera position, file units
    target : (3,)     the point looked at (the center of view)
    up : (3,)         unit vector, the top of the picture, perpendicular to direction
    direction : (3,)  unit vector, the view direction D (from position to target)
    fov_deg : float   vertical field of view
    distance : float  |target - position|, file units
    how : str         how the direction, its sign and the distance were chosen
    unit_scale : float  meters per unit of position, target and distance
    """

    position: np.ndarray
    target: np.ndarray
    up: np.ndarray
    direction: np.ndarray
    fov_deg: float
    distance: float
    how: str = ""
    unit_scale: float = 1.0

    def to_dict(self) -> dict:
        return {
            "format": FORMAT,
            "version": VERSION,
            "position": [float(x) for x in self.position],
            "target": [float(x) for x in self.target],
            "up": [float(x) for x in self.up],
            "direction": [float(x) for x in self.direction],
            "fov_deg": float(self.fov_deg),
            "distance": float(self.distance),
            "unit_scale": float(self.unit_scale),
            "how": self.how,
        }

    def to_json(self, indent: int | None = 2) -> str:
        """JSON text: position, target, up, direction, fov_deg, distance, unit_scale, how."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    @classmethod
    def from_dict(cls, data: dict, source: str = "<camera>") -> "CameraPlacement":
        if not isinstance(data, dict):
            raise ValueError(f"{source}: a camera must be a JSON object, got {type(data).__name__}")
        if data.get("format", FORMAT) != FORMAT:
            raise ValueError(f"{source}: field 'format' is {data.get('format')!r}, expected {FORMAT!r}")
        version = data.get("version", VERSION)
        if not isinstance(version, int) or isinstance(version, bool) or not 1 <= version <= VERSION:
            raise ValueError(f"{source}: field 'version' is {version!r}, this reader knows 1..{VERSION}")
        vectors = {}
        for name in ("position", "target", "up", "direction"):
            if name not in data:
                raise ValueError(f"{source}: missing field {name!r}")
            value = np.asarray(data[name], dtype=float) if _is_number_list(data[name]) else None
            if value is None or value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"{source}: field {name!r} must be 3 finite numbers, got {data[name]!r}")
            vectors[name] = value
        numbers = {}
        for name, default in (("fov_deg", None), ("distance", None), ("unit_scale", 1.0)):
            value = data.get(name, default)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) \
                    or value <= 0:
                raise ValueError(f"{source}: field {name!r} must be a positive number, got {value!r}")
            numbers[name] = float(value)
        how = data.get("how", "")
        if not isinstance(how, str):
            raise ValueError(f"{source}: field 'how' must be a string")
        return cls(how=how, **vectors, **numbers)

    @classmethod
    def from_json(cls, text: str, source: str = "<camera>") -> "CameraPlacement":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"{source}: line {error.lineno}: not JSON ({error.msg})") from None
        return cls.from_dict(data, source)

    def in_meters(self) -> "CameraPlacement":
        """The same camera with lengths in meters."""
        s = self.unit_scale
        return CameraPlacement(self.position * s, self.target * s, self.up.copy(), self.direction.copy(),
                               self.fov_deg, self.distance * s, self.how, 1.0)


def _is_number_list(value) -> bool:
    return isinstance(value, (list, tuple)) and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)


# ---------------------------------------------------------------- inputs

def _window(window, n_frames: int) -> tuple[int, int]:
    if window is None:
        return 0, n_frames
    window = getattr(window, "window", window)  # an ExaggerationResult works too
    try:
        first, stop = (int(w) for w in window)
    except (TypeError, ValueError):
        raise ValueError(f"window must be (first, stop) frame indices, got {window!r}") from None
    if not 0 <= first < stop <= n_frames:
        raise ValueError(f"window ({first}, {stop}) is not inside the clip's {n_frames} frames")
    return first, stop


def _group_points(body_map, group, center, n_points: int):
    """(chains as a tuple of index tuples, center index, body map or None)."""
    if hasattr(body_map, "groups"):
        if group is None:
            raise ValueError(f"group is required with a body map (one of {sorted(body_map.groups)})")
        if group not in body_map.groups:
            raise ValueError(f"unknown group {group!r}; the body map has {sorted(body_map.groups)}")
        limb = body_map.groups[group]
        chains = tuple(tuple(int(i) for i in c) for c in limb.chains) or (tuple(int(i) for i in limb.points),)
        center = int(limb.center) if center is None else int(center)
        found = body_map
    else:
        if body_map is None:
            raise ValueError("pass a BodyMap and a group, or the group's point indices as a chain or chains")
        items = list(body_map)
        if items and all(isinstance(i, (int, np.integer)) for i in items):
            chains = (tuple(int(i) for i in items),)
        else:
            chains = tuple(tuple(int(i) for i in c) for c in items)
        if center is None:
            first = chains[0] if chains else ()
            center = first[len(first) // 2] if first else None
        found = None
    if not chains or any(len(c) == 0 for c in chains) or center is None:
        raise ValueError("the group has no points")
    for c in chains + ((center,),):
        for i in c:
            if not 0 <= int(i) < n_points:
                raise ValueError(f"point index {i} out of range for {n_points} points")
    return chains, int(center), found


def _links(chains) -> np.ndarray:
    """(E, 2) unique consecutive pairs along the chains."""
    pairs = []
    seen = set()
    for chain in chains:
        for a, b in zip(chain, chain[1:]):
            if (a, b) not in seen and a != b:
                seen.add((a, b))
                pairs.append((a, b))
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def _up_vector(up_axis: int) -> np.ndarray:
    e = np.zeros(3)
    e[check_up_axis(up_axis)] = 1.0
    return e


def _horizontal(v, up) -> np.ndarray:
    return v - np.dot(v, up) * up


def character_height(positions, up_axis: int = 1) -> float:
    """Median over frames of the vertical extent of all points, file units."""
    h = np.asarray(positions)[..., up_axis]
    return float(np.median(h.max(axis=1) - h.min(axis=1))) if h.size else 0.0


def character_front(positions, body_map=None, up_axis: int = 1, front=None) -> tuple[np.ndarray, str]:
    """Unit horizontal vector the character faces, and how it was found (module docstring)."""
    up = _up_vector(up_axis)
    if front is not None:
        f = _unit(_horizontal(np.asarray(front, dtype=float), up))
        if not np.linalg.norm(f) > 0:
            raise ValueError(f"front {front!r} has no horizontal component")
        return f, "given"
    if body_map is not None and hasattr(body_map, "segments"):
        for left, right, what in (("left_thigh", "right_thigh", "hips"),
                                  ("left_upper_arm", "right_upper_arm", "shoulders")):
            if left in body_map.segments and right in body_map.segments:
                li, ri = body_map.segments[left].proximal, body_map.segments[right].proximal
                lateral = _horizontal(np.mean(positions[:, li] - positions[:, ri], axis=0), up)
                if np.linalg.norm(lateral) > 1e-9 * max(1.0, character_height(positions, up_axis)):
                    return _unit(np.cross(_unit(lateral), up)), f"from the {what}"
    z = np.array([0.0, -1.0, 0.0]) if up_axis == 2 else np.array([0.0, 0.0, 1.0])
    return z, "convention (+Z, or -Y when Z is up)"


# ---------------------------------------------------------------- the paper's direction

def view_terms(positions, links, first: int, stop: int, weighted: bool, tiny: float) -> np.ndarray:
    """(M, 3) the kept terms U/|U| and V/|V| (or U and V when weighted) of the window."""
    if stop - first < 2 or links.size == 0:
        return np.zeros((0, 3))
    window = positions[first:stop]
    a0, a1 = window[:-1, links[:, 0]], window[1:, links[:, 0]]   # (T-1, E, 3)
    b0, b1 = window[:-1, links[:, 1]], window[1:, links[:, 1]]
    u = np.cross(b0 - a0, b1 - a0)
    v = np.cross(b1 - a0, a1 - a0)
    terms = np.concatenate([u, v], axis=0).reshape(-1, 3)
    norms = np.linalg.norm(terms, axis=1)
    keep = norms > tiny
    terms, norms = terms[keep], norms[keep]
    return terms if weighted else terms / norms[:, None]


def view_direction(terms) -> tuple[np.ndarray | None, str]:
    """D = -S/|S| from the terms, the principal axis when the sum cancels, None without terms."""
    if len(terms) == 0:
        return None, "no motion"
    s = terms.sum(axis=0)
    total = np.linalg.norm(terms, axis=1).sum()
    if np.linalg.norm(s) >= CANCEL_RATIO * total:
        return -s / np.linalg.norm(s), "D = -S/|S|"
    scatter = terms.T @ terms
    values, vectors = np.linalg.eigh(scatter)
    axis = vectors[:, -1]
    # keep the sign of the (small) sum so that the result does not depend on eigh's sign;
    # a sum exactly across the axis (a perfectly symmetric back-and-forth) gives no sign:
    # then the axis's largest component is made positive
    along_sum = float(np.dot(axis, s))
    if along_sum == 0.0:
        along_sum = -float(axis[np.argmax(np.abs(axis))])
    if along_sum > 0:
        axis = -axis
    return axis, "principal axis of the normals (the signed sum cancels: back-and-forth motion)"


def _choose_sign(direction, front, up, side_hint, paper_sign_known: bool) -> tuple[np.ndarray, str]:
    """Flip D so that the camera (at CV - distance * D) is on the preferred side."""
    offset = -direction
    along_front = float(np.dot(direction, front))
    along_up = float(np.dot(direction, up))
    if abs(along_front) >= SIGN_THRESHOLD:
        flip, rule = np.dot(offset, front) < 0, "camera on the side the character faces"
    elif abs(along_up) >= SIGN_THRESHOLD:
        flip, rule = np.dot(offset, up) < 0, "camera above the character"
    elif side_hint is not None and abs(np.dot(direction, side_hint)) >= SIGN_THRESHOLD:
        flip, rule = np.dot(offset, side_hint) < 0, "camera on the side of the group"
    else:
        flip, rule = False, "the paper's sign of S" if paper_sign_known else "the sign of the summed normals"
    return (-direction if flip else direction), rule


def _camera_up(direction, up, front) -> np.ndarray:
    camera_up = up - np.dot(up, direction) * direction
    if np.linalg.norm(camera_up) < 1e-6:      # looking straight down or up
        camera_up = front - np.dot(front, direction) * direction
    return _unit(camera_up)


def _default_distance(positions, up_axis: int, fov_deg: float) -> float:
    height = character_height(positions, up_axis)
    if height <= 0:
        height = max(float(np.ptp(positions.reshape(-1, 3), axis=0).max()), 1.0)
    return 1.3 * height / (2.0 * math.tan(math.radians(fov_deg) / 2.0))


def _place(target, direction, distance, up, front, fov_deg, how, unit_scale) -> CameraPlacement:
    direction = _unit(direction)
    return CameraPlacement(position=target - distance * direction, target=np.asarray(target, dtype=float),
                           up=_camera_up(direction, up, front), direction=direction, fov_deg=float(fov_deg),
                           distance=float(distance), how=how, unit_scale=float(unit_scale))


def auto_camera(positions, frame_time: float, body_map=None, group: str | None = None, window=None,
                distance: float | None = None, weighted: bool = False, *, center: int | None = None,
                up_axis: int = 1, front=None, fov_deg: float = DEFAULT_FOV_DEG, min_speed: float = 0.005,
                unit_scale: float = 1.0, side: str = DEFAULT_CAMERA_SIDE) -> CameraPlacement:
    """Place the camera to show the motion of a group (the paper's section 6.2).

    Parameters
    ----------
    positions : (F, P, 3)
        Joint positions (the exaggerated ones), file units.
    frame_time : float
        Seconds per frame.
    body_map : BodyMap, or a chain of point indices, or a sequence of chains
        With a BodyMap the group's chains and center joint are used.
    group : str
        A group of the body map (``"right_arm"``...); ignored with explicit indices.
    window : (first, stop) frame indices, or an object with ``.window``, or None for the whole clip
    distance : float or None
        Camera to center of view, file units; None frames the whole character.
    weighted : bool
        The size-weighted variant (no normalization of U and V).
    center : int or None
        Center-of-view point (default: the group's center joint, or the middle of the chain).
    up_axis : int
    front : (3,) or None
        The direction the character faces; None finds it (module docstring).
    fov_deg : float
    min_speed : float
        In character heights per second: slower terms are skipped as ~0.
    unit_scale : float
        Meters per file unit, recorded with the placement.
    side : "facing" or "paper"
        "facing" chooses the side of the motion plane by the rules of the module
        docstring (the side the character faces first); "paper" keeps the sign of
        D = -S/|S| (on the bundled punch the two are opposite).

    Returns
    -------
    CameraPlacement
    """
    if side not in CAMERA_SIDES:
        raise ValueError(f"side must be one of {CAMERA_SIDES}, got {side!r}")
    positions = check_positions(positions)
    if not frame_time > 0:
        raise ValueError(f"frame_time must be positive, got {frame_time}")
    if not 0 < fov_deg < 180:
        raise ValueError(f"fov_deg must be in (0, 180), got {fov_deg}")
    if distance is not None and not distance > 0:
        raise ValueError(f"distance must be positive, got {distance}")
    up = _up_vector(up_axis)
    first, stop = _window(window, positions.shape[0])
    chains, center, found = _group_points(body_map, group, center, positions.shape[1])
    span = positions[first:stop]
    height = character_height(span, up_axis) or 1.0
    front_vector, front_how = character_front(span, found, up_axis, front)
    target = span[:, center].mean(axis=0)
    if distance is None:
        distance = _default_distance(span, up_axis, fov_deg)
        distance_how = "; distance frames the character"
    else:
        distance_how = "; distance given"
    tiny = (min_speed * height * frame_time) * (0.1 * height)
    terms = view_terms(positions, _links(chains), first, stop, weighted, tiny)
    direction, how = view_direction(terms)
    if direction is None:
        direction = -front_vector
        how = "fallback: front view (no motion of the group in the window)"
    elif side == "paper":
        how = f"{how}{' (size-weighted)' if weighted else ''}; the paper's side (sign of -S kept)"
    else:
        body_center = span.reshape(-1, 3).mean(axis=0)
        side = _horizontal(target - body_center, up)
        side = _unit(side) if np.linalg.norm(side) > 0.05 * height else None
        direction, rule = _choose_sign(direction, front_vector, up, side, how.startswith("D ="))
        floor = float(span[..., up_axis].min())
        below = target[up_axis] - distance * direction[up_axis] < floor
        if below and target[up_axis] + distance * direction[up_axis] >= floor:
            direction, rule = -direction, rule + ", flipped to keep the camera above the floor"
        how = f"{how}{' (size-weighted)' if weighted else ''}; {rule}"
    how += f"{distance_how}; front {front_how}"
    return _place(target, direction, distance, up, front_vector, fov_deg, how, unit_scale)


def classic_views(positions, body_map=None, group: str | None = None, *, window=None,
                  distance: float | None = None, center: int | None = None, up_axis: int = 1, front=None,
                  fov_deg: float = DEFAULT_FOV_DEG, unit_scale: float = 1.0) -> dict:
    """The front, side (from the character's right) and top views, for comparison.

    They look at the group's center of view when a group (or ``center``) is
    given, else at the mean of all points over the window; the distance is the
    same default as :func:`auto_camera`. Returns ``{"front", "side", "top"}`` ->
    CameraPlacement.
    """
    positions = check_positions(positions)
    up = _up_vector(up_axis)
    first, stop = _window(window, positions.shape[0])
    span = positions[first:stop]
    found = body_map if hasattr(body_map, "segments") else None
    if group is not None or center is not None:
        # a center alone needs no group (nor a body map): it is the one point looked at
        points = body_map if group is not None else (int(center),)
        _, center, _ = _group_points(points, group, center, positions.shape[1])
        target = span[:, center].mean(axis=0)
    else:
        target = span.reshape(-1, 3).mean(axis=0)
    front_vector, front_how = character_front(span, found, up_axis, front)
    left = np.cross(up, front_vector)
    if distance is None:
        distance = _default_distance(span, up_axis, fov_deg)
    views = {
        "front": (-front_vector, "classic front view"),
        "side": (left, "classic side view, from the character's right"),
        "top": (-up, "classic top view, the character's front at the top of the picture"),
    }
    return {name: _place(target, d, distance, up, front_vector, fov_deg, f"{how}; front {front_how}", unit_scale)
            for name, (d, how) in views.items()}


# ---------------------------------------------------------------- framing the whole character

def view_basis(direction, up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, forward) unit vectors of a camera looking along ``direction``
    with ``up`` at the top of the picture (three.js: the camera looks down its -Z)."""
    forward = _unit(np.asarray(direction, dtype=float))
    top = np.asarray(up, dtype=float) - np.dot(up, forward) * forward
    if np.linalg.norm(top) < 1e-9:
        raise ValueError("the camera's up is along its direction: no picture orientation")
    top = _unit(top)
    return _unit(np.cross(forward, top)), top, forward


def project(placement: CameraPlacement, points, aspect: float) -> np.ndarray:
    """Normalised device coordinates of ``points`` (..., 3) seen by a perspective
    camera with the placement's vertical field of view and ``aspect`` = width / height.

    Returns (..., 3): x and y in [-1, 1] inside the picture, and the depth in
    front of the camera (file units; <= 0 is behind it).
    """
    right, top, forward = view_basis(placement.direction, placement.up)
    relative = np.asarray(points, dtype=float) - placement.position
    depth = relative @ forward
    tan_half = math.tan(math.radians(placement.fov_deg) / 2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (relative @ right) / (depth * tan_half * aspect)
        y = (relative @ top) / (depth * tan_half)
    return np.stack([x, y, depth], axis=-1)


def frame_points(points, direction, up, *, fov_deg: float = DEFAULT_FOV_DEG, aspect: float = 4 / 3,
                 margin: float = 0.08, near: float = 0.0, min_distance: float = 0.0, target=None,
                 how: str = "", unit_scale: float = 1.0) -> CameraPlacement:
    """The closest camera looking along ``direction`` that sees every one of ``points``.

    points : (..., 3)   every joint of every frame to keep in view, file units
    direction, up : (3,) the view direction and the top of the picture (kept)
    fov_deg, aspect :   the view's vertical field of view and width / height
    margin :            fraction of the half-picture kept free at each edge
    near :              every point stays at least this far in front of the camera
    min_distance :      never closer than this to the target
    target : (3,) or None  the point to look at; None centres the points in the picture

    The camera is at ``target - distance * direction``. A point p (relative
    to the target: x right, y up, z along the direction) is inside the picture
    when ``|x| <= (distance + z) * tan(fov/2) * aspect * (1 - margin)`` and the same
    for y without the aspect, so every point gives a lower bound on the distance.
    With ``target=None`` the target slides in the picture plane: the offset
    ``a`` that minimises ``max_p(|x_p - a| / t - z_p)`` is where its two halves
    meet, ``a = t (A - B) / 2`` with ``A = max(x/t - z)`` and ``B = max(-x/t - z)``,
    and the distance is then ``(A + B) / 2`` (the same for y).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) == 0 or not np.all(np.isfinite(points)):
        raise ValueError("frame_points needs at least one finite point")
    if not 0 < fov_deg < 180 or not aspect > 0 or not 0 <= margin < 1:
        raise ValueError(f"need 0 < fov_deg < 180, aspect > 0 and 0 <= margin < 1; got "
                         f"{fov_deg}, {aspect}, {margin}")
    right, top, forward = view_basis(direction, up)
    centre = points.mean(axis=0) if target is None else np.asarray(target, dtype=float)
    relative = points - centre
    x, y, z = relative @ right, relative @ top, relative @ forward
    tan_y = math.tan(math.radians(fov_deg) / 2.0) * (1.0 - margin)
    tan_x = tan_y * aspect
    shift, needed = np.zeros(2), []
    for axis, (coordinate, slope) in enumerate(((x, tan_x), (y, tan_y))):
        high, low = np.max(coordinate / slope - z), np.max(-coordinate / slope - z)
        if target is None:
            shift[axis] = slope * (high - low) / 2.0
            needed.append((high + low) / 2.0)
        else:
            needed.append(max(high, low))
    centre = centre + shift[0] * right + shift[1] * top
    z = (points - centre) @ forward
    distance = max(*needed, float(near - z.min()), float(min_distance), 1e-9)
    return CameraPlacement(position=centre - distance * forward, target=centre, up=top, direction=forward,
                           fov_deg=float(fov_deg), distance=float(distance), how=how,
                           unit_scale=float(unit_scale))


def framed(placement: CameraPlacement, positions, window=None, *, aspect: float = 4 / 3,
           margin: float = 0.08, keep_distance: bool = True) -> CameraPlacement:
    """``placement`` turned into a view of the whole character over the window.

    The direction and up are kept (the paper's D for the automatic camera); the
    target slides in the picture plane to centre the character and the camera
    moves back until every point of every frame of the window is inside the
    picture of a view with this ``aspect``. With ``keep_distance`` a placement
    already farther away keeps its distance.
    """
    positions = check_positions(positions)
    first, stop = _window(window, positions.shape[0])
    span = positions[first:stop]
    height = character_height(span) or 1.0
    result = frame_points(span, placement.direction, placement.up, fov_deg=placement.fov_deg, aspect=aspect,
                          margin=margin, near=0.05 * height,
                          min_distance=placement.distance if keep_distance else 0.0,
                          how=placement.how + "; framed: every joint of the window in view",
                          unit_scale=placement.unit_scale)
    return result
