"""The paper's mesh deformation (section 5.2, equations 8 and 9), vectorized over frames.

For every frame t and segment M of the character:

1. Length. The distal half of M (the vertices whose normal has N_y < 0) is
   translated along the bone by ``L_t - L_rest``, where L_t is the distance
   between M's proximal and distal joints in the exaggerated positions; the
   mesh then spans its joints exactly in every frame. In the local frame the
   bone points along -y (see ``workbench.mesh.character``), so the translation
   is ``(0, -(L_t - L_rest), 0)``.
2. Width and height. With i the index of M in the selected group's hierarchy
   (0 for the root limb), Mesh Scale ``MS_i = magnitude + i * F`` (equation 8,
   F the expansion factor, default 2.0, the UI offering 1.2 to 3.3), and
   ``v_xz += N_xz * MS_i * ms_unit * (L_t / L0_t) * fade_t`` (equation 9),
   with L0_t the length in the original motion and fade_t in [0, 1] the
   exaggeration's own fade in and out. Segments outside the group keep MS = 0.

The unit of MS
--------------
The paper gives none. Here one MS unit is ``MS_UNIT_FRACTION`` = 0.5 % of the
character's rest height (about 8.5 mm on a 1.7 m character): magnitude 3 with
F = 2 on an arm gives MS = 3, 5, 7, i.e. the upper arm, forearm and hand grow
by about 2.5, 4.3 and 6 cm along their normals at the peak of the fade; the
upper arm gains about half its width, the hand more than doubles, growing
along the hierarchy as in the paper's Figure 4.

"No exaggeration" is a frame whose fade is 0 and whose joints are where the
original put them: such a frame is the rest mesh moved rigidly (the MS of the
paper's equation 8 is not 0 at magnitude 1, so a magnitude-1 order still
thickens the limbs inside its window, as the paper's formula says).

World transforms
----------------
Each segment's local frame sits at its proximal joint with -y along the bone
to the distal joint. Its twist about the bone comes from the rest pose: the
rest frame is carried by the body's facing (from the hips, world up +y) and by
the shortest rotation ("swing") from the bone's rest direction to its current
direction, both in body coordinates. The swing is singular only when a bone
points exactly opposite its rest direction (an arm through the chest, a thigh
straight up); a fixed half turn is used there.

Glossary (shapes)
-----------------
F frames, S = 16 segments, V vertices per segment, P skeleton points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.checks import check_positions
from workbench.mesh.character import Character, body_frame, segment_ends
from workbench.motion.rotations import shortest_arc_matrices

__all__ = [
    "MS_UNIT_FRACTION", "DEFAULT_EXPANSION", "EXPANSION_RANGE", "DeformedFrames", "MorphTargets",
    "hierarchy_index", "mesh_scale", "segment_frames", "deform", "morph_targets",
    "rotation_quaternions",
]

#: one unit of Mesh Scale, as a fraction of the character's rest height
MS_UNIT_FRACTION = 0.005
#: the paper's expansion factor F (its Figure 4 uses 2)
DEFAULT_EXPANSION = 2.0
#: the range the paper found to look good, offered by the UI
EXPANSION_RANGE = (1.2, 3.3)


def hierarchy_index(character: Character, body_map, group: str) -> np.ndarray:
    """Index i of each segment in the group's hierarchy (-1 outside the group).

    i counts the group's other segments whose proximal joint is a strict
    ancestor of this segment's proximal joint ("the deeper in the hierarchy the
    proximal joint stands, the larger the mesh"). Without the skeleton's parents
    the group's chains (root -> end point lists) give the ancestors.

    Returns
    -------
    array of int, shape (S,)
    """
    if group not in body_map.groups:
        raise ValueError(f"unknown limb group {group!r}; the body map has {tuple(body_map.groups)}")
    g = body_map.groups[group]
    names = character.names
    members = [names.index(n) for n in g.segments if n in names]
    unknown = [n for n in g.segments if n not in names]
    if unknown:
        raise ValueError(f"limb group {group!r} lists unknown segment(s) {unknown}")
    ancestors = {}
    for k in members:
        p = int(character.proximal[k])
        if character.parents is not None:
            chain, q = set(), int(character.parents[p])
            while q >= 0:
                chain.add(q)
                q = int(character.parents[q])
        else:
            chain = set()
            for c in g.chains:
                c = [int(x) for x in c]
                if p in c:
                    chain.update(c[:c.index(p)])
        ancestors[k] = chain
    out = np.full(len(names), -1, dtype=np.int64)
    for k in members:
        out[k] = sum(int(character.proximal[m]) in ancestors[k] for m in members if m != k)
    return out


def mesh_scale(hierarchy: np.ndarray, magnitude: float, expansion: float = DEFAULT_EXPANSION
               ) -> np.ndarray:
    """MS_i = magnitude + i * F for the group's segments, 0 elsewhere (equation 8).

    Returns
    -------
    array, shape (S,), in MS units (see the module docstring)
    """
    if not np.isfinite(expansion) or expansion < 0:
        raise ValueError(f"expansion factor must be a finite number >= 0, got {expansion}")
    hierarchy = np.asarray(hierarchy)
    return np.where(hierarchy >= 0, float(magnitude) + hierarchy * float(expansion), 0.0)


def segment_frames(character: Character, positions: np.ndarray):
    """Each segment's world rotation, proximal position and length in every frame.

    Parameters
    ----------
    positions : array, shape (F, P, 3), file units

    Returns
    -------
    rotations : array, shape (F, S, 3, 3), columns = the local x, y, z axes in the world
    translations : array, shape (F, S, 3), the proximal joints
    lengths : array, shape (F, S)
    """
    positions = check_positions(positions)
    needed = int(max(character.proximal.max(), character.distal.max())) + 1
    if positions.shape[1] < needed:
        raise ValueError(f"positions have {positions.shape[1]} points; the character's body map "
                         f"needs {needed}")
    prox, dist = segment_ends(character, positions)
    bone = dist - prox
    lengths = np.linalg.norm(bone, axis=-1)
    R0 = character.rest_rotations
    rest_dir = -R0[:, :, 1]
    B0 = character.rest_body
    a = rest_dir @ B0  # (S, 3): B0^T d0, the rest direction in body coordinates
    perpendicular = R0[:, :, 0] @ B0
    B = body_frame(positions[:, character.hips[0]], positions[:, character.hips[1]])  # (F, 3, 3)
    direction = np.where(lengths[..., None] > 1e-12, bone / np.maximum(lengths, 1e-300)[..., None],
                         rest_dir[None])
    b = np.einsum("fji,fsj->fsi", B, direction)
    S = shortest_arc_matrices(a, b, perpendicular)
    rest_in_body = np.einsum("ji,sjk->sik", B0, R0)  # B0^T R0, (S, 3, 3)
    rotations = B[:, None] @ S @ rest_in_body[None]
    return rotations, prox, lengths


def rotation_quaternions(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotations (F, S, 3, 3), sign-continuous over frames.

    Returns
    -------
    array, shape (F, S, 4)
    """
    from scipy.spatial.transform import Rotation

    shape = rotations.shape[:-2]
    q = Rotation.from_matrix(rotations.reshape(-1, 3, 3)).as_quat().reshape(shape + (4,))
    if q.ndim >= 2 and len(q) > 1:
        dots = np.einsum("f...i,f...i->f...", q[1:], q[:-1])
        flips = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
        q[1:] *= flips[..., None]
    return q


@dataclass(frozen=True, eq=False)
class DeformedFrames:
    """The deformation of every frame, kept compact: vertices are made on demand.

    Attributes
    ----------
    character : Character
    rotations : array, shape (F, S, 3, 3)
    translations : array, shape (F, S, 3), file units (the proximal joints)
    lengths : array, shape (F, S), the exaggerated bone lengths L_t
    original_lengths : array, shape (F, S), L0_t in the original motion
    fade : array, shape (F,), in [0, 1]
    hierarchy : array of int, shape (S,), i of equation 8 (-1 outside the group)
    mesh_scale : array, shape (S,), MS_i in MS units
    ms_unit : float
        File units per MS unit (``MS_UNIT_FRACTION * character.height``).
    expansion : float
    frame_time : float
    group : str
    magnitude : float
    swell : array, shape (F, S), optional
        A performance of several orders: per frame and segment the largest
        fade * MS_i of its orders (``deform``'s ``swellings``); None for one order.
    """

    character: Character
    rotations: np.ndarray
    translations: np.ndarray
    lengths: np.ndarray
    original_lengths: np.ndarray
    fade: np.ndarray
    hierarchy: np.ndarray
    mesh_scale: np.ndarray
    ms_unit: float
    expansion: float
    frame_time: float
    group: str
    magnitude: float
    swell: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return int(self.lengths.shape[0])

    @property
    def ratio(self) -> np.ndarray:
        """(F, S) newLength / originalLength (1 where the original length is 0)."""
        L0 = self.original_lengths
        return np.where(L0 > 1e-12, self.lengths / np.where(L0 > 1e-12, L0, 1.0), 1.0)

    @property
    def growth(self) -> np.ndarray:
        """(F, S) MS_i * newLength / originalLength * fade: equation 9's factor, MS units
        (with ``swell``, the performance's combined fade * MS_i in place of the one order's)."""
        swell = self.fade[:, None] * self.mesh_scale[None, :] if self.swell is None else self.swell
        return swell * self.ratio

    @property
    def stretch(self) -> np.ndarray:
        """(F, S) L_t - L_rest, file units: the distal half's translation."""
        return self.lengths - self.character.rest_lengths[None, :]

    @property
    def transforms(self) -> np.ndarray:
        """(F, S, 4, 4) local -> world matrices, file units."""
        out = np.zeros(self.rotations.shape[:2] + (4, 4))
        out[..., :3, :3] = self.rotations
        out[..., :3, 3] = self.translations
        out[..., 3, 3] = 1.0
        return out

    def quaternions(self) -> np.ndarray:
        """(F, S, 4) the rotations as unit quaternions (x, y, z, w)."""
        return rotation_quaternions(self.rotations)

    def _frames(self, frames):
        return slice(None) if frames is None else frames

    def local_vertices(self, frames=None) -> np.ndarray:
        """The deformed vertices in each segment's local frame (equations 8-9 directly).

        Parameters
        ----------
        frames : None, slice or index array
            Which frames (all by default).

        Returns
        -------
        array, shape (F', S, V, 3), file units (a view of a component-major block)
        """
        ch = self.character
        sel = self._frames(frames)
        stretch = self.stretch[sel]
        growth = self.growth[sel] * self.ms_unit
        # component by component, each a contiguous (F', S, V) block: x, y, z
        base = np.moveaxis(ch.vertices, -1, 0)
        normals = np.moveaxis(ch.normals, -1, 0)
        out = np.empty((3,) + stretch.shape + base.shape[-1:])
        for axis in (0, 2):  # equation 9: v_xz += N_xz * MS * ratio * fade
            np.multiply(growth[..., None], normals[axis], out=out[axis])
            out[axis] += base[axis]
        np.multiply(stretch[..., None], ch.distal_mask, out=out[1])  # the distal half follows
        np.subtract(base[1], out[1], out=out[1])  # the new length along -y
        out = np.moveaxis(out, 0, -1)
        return out

    def world_vertices(self, frames=None) -> np.ndarray:
        """(F', S, V, 3) the deformed vertices in the world, file units."""
        sel = self._frames(frames)
        local = self.local_vertices(frames)
        R = self.rotations[sel]
        return local @ np.swapaxes(R, -1, -2) + self.translations[sel][..., None, :]


def deform(character: Character, result, body_map, expansion: float = DEFAULT_EXPANSION, *,
           ms_unit: float | None = None, swellings=None) -> DeformedFrames:
    """Deform the character by an exaggeration result (paper section 5.2).

    Parameters
    ----------
    character : Character
    result : ExaggerationResult
        Reads ``positions`` (F, P, 3) and ``original`` (F, P, 3) in file units,
        ``fade`` (F,) in [0, 1], ``frame_time`` and ``order.group``,
        ``order.magnitude``.
    body_map : BodyMap
    expansion : float
        The expansion factor F of equation 8.
    ms_unit : float, optional
        File units per MS unit; default ``MS_UNIT_FRACTION * character.height``.
    swellings : sequence of (group, magnitude, fade (F,)), optional
        Every order of a performance (``workbench.pipeline.orders``): each
        swells its own group by its own magnitude while its fade is on; where
        orders overlap on a segment the largest swelling holds. Default: the
        result's own order and fade.
    """
    positions = np.asarray(result.positions, dtype=np.float64)
    original = np.asarray(result.original, dtype=np.float64)
    if original.shape != positions.shape:
        raise ValueError(f"result.original has shape {original.shape} but result.positions has "
                         f"{positions.shape}")
    fade = np.asarray(result.fade, dtype=np.float64)
    if fade.shape != positions.shape[:1]:
        raise ValueError(f"result.fade must have shape ({positions.shape[0]},), got {fade.shape}")
    if not np.all(np.isfinite(fade)) or fade.min(initial=0) < 0 or fade.max(initial=0) > 1:
        raise ValueError("result.fade must lie in [0, 1]")
    order = result.order
    hierarchy = hierarchy_index(character, body_map, order.group)
    scale = mesh_scale(hierarchy, order.magnitude, expansion)
    rotations, translations, lengths = segment_frames(character, positions)
    L0 = np.linalg.norm(np.subtract(*segment_ends(character, original)[::-1]), axis=-1)
    unit = MS_UNIT_FRACTION * character.height if ms_unit is None else float(ms_unit)
    swell = None
    if swellings is not None:
        swell = np.zeros((positions.shape[0], len(character.segments)))
        for group, magnitude, part_fade in swellings:
            part_fade = np.asarray(part_fade, dtype=np.float64)
            if part_fade.shape != fade.shape:
                raise ValueError(f"the fade of the {group!r} order has shape {part_fade.shape}, "
                                 f"expected {fade.shape}")
            part = mesh_scale(hierarchy_index(character, body_map, group), magnitude, expansion)
            np.maximum(swell, part_fade[:, None] * part[None, :], out=swell)
    return DeformedFrames(character=character, rotations=rotations, translations=translations,
                          lengths=lengths, original_lengths=L0, fade=fade, hierarchy=hierarchy,
                          mesh_scale=scale, ms_unit=unit, expansion=float(expansion),
                          frame_time=float(result.frame_time), group=str(order.group),
                          magnitude=float(order.magnitude), swell=swell)


@dataclass(frozen=True, eq=False)
class MorphTargets:
    """The deformation as two morph targets per segment and their weights.

    ``vertices(t) = base + weights[t, s, 0] * length[s] + weights[t, s, 1] * girth[s]``

    Attributes
    ----------
    names : tuple of str, length S
    length : array, shape (S, V, 3)
        The distal half moved by one rest length along the bone: (0, -L_rest, 0)
        on the distal vertices, 0 elsewhere. Its weight is (L_t - L_rest) / L_rest.
    girth : array, shape (S, V, 3)
        One MS unit along the normals' xz part: N_xz * ms_unit. Its weight is
        MS_i * fade_t * L_t / L0_t (equation 9's factor).
    weights : array, shape (F, S, 2)

    Both targets belong to the character (they do not depend on the order), so a
    viewer can keep the geometry and play any exaggeration from its weights.
    """

    names: tuple
    length: np.ndarray
    girth: np.ndarray
    weights: np.ndarray

    def reconstruct(self, base: np.ndarray, frames=None) -> np.ndarray:
        """(F', S, V, 3) base (S, V, 3) plus the weighted targets (a transposed view)."""
        w = self.weights if frames is None else self.weights[frames]
        n_frames, n_seg = w.shape[:2]
        # one small matrix product per segment: [1, w0, w1] @ [base; length; girth]
        coef = np.concatenate([np.ones((n_frames, n_seg, 1)), w], axis=-1).transpose(1, 0, 2)
        stacked = np.stack([np.broadcast_to(base, self.length.shape), self.length, self.girth],
                           axis=1).reshape(n_seg, 3, -1)
        out = np.matmul(coef, stacked)  # (S, F', V * 3)
        return out.reshape(n_seg, n_frames, -1, 3).transpose(1, 0, 2, 3)


def morph_targets(character: Character, deformed: DeformedFrames) -> MorphTargets:
    """The real-time form of ``deformed``: per segment a distal-translation target and a
    normal-offset target, with per-frame weights (see ``MorphTargets``)."""
    rest = character.rest_lengths
    length = np.zeros(character.vertices.shape)
    length[..., 1] = np.where(character.distal_mask, -rest[:, None], 0.0)
    girth = character.normals * np.array([1.0, 0.0, 1.0]) * deformed.ms_unit
    weights = np.stack([deformed.stretch / rest[None, :], deformed.growth], axis=-1)
    return MorphTargets(names=character.names, length=length, girth=girth, weights=weights)
