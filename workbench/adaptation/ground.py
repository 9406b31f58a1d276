"""Ground constraint (paper section 6.1).

After exaggeration a stretched leg (or a stretched arm reaching down) can go
through the floor. This module detects the support phases of the ORIGINAL
clip, estimates the height of the ground from them, and corrects the
exaggerated positions so that

* a foot that is in support in the original keeps its support joint at its
  original height (no sinking, no floating), and
* no point of the body is below the ground in any frame.

The paper's two correction cases (lift the character / shrink the limbs by
``h(J_above) / (h(J_above) - h(J_under))``) are a few vectorized numpy passes
over arrays of shape (F, P, 3). Why this is written here rather than taken from
a library: docs/design.md.

Glossary (shapes)
-----------------
F   frames, P points (joints and End Sites, as from forward kinematics),
K   feet (usually 2), each given as an (ankle, toe) pair of point indices.
positions, original : (F, P, 3) in file units; ``unit_scale`` meters per unit.
heights             : the coordinate along ``up_axis``.

Support phases (computed on the original clip)
-----------------------------------------------
For each contact point (ankle and toe of each foot) its *resting height* r is
the 5th percentile of its height over the frames where it is slow (all frames
if it is never slow): joint centers sit above the floor by different amounts
(an ankle ~8-12 cm, a toe joint 2-7 cm in the CMU and Bandai Namco clips), so
the height threshold is applied to ``height - r``. A point is *in contact*
when ``height - r < height_threshold`` and ``speed < speed_threshold``
(meters and meters per second, converted with ``unit_scale``); a foot is in
support when at least one of its two points is (the paper's rule). Hysteresis:
a support phase starts when the strict thresholds are met and goes on while
the thresholds times ``hysteresis`` are met. Gaps and phases shorter than
``min_duration`` seconds are then removed (gaps filled first), except at the
clip's ends, where the clip may have cut them. The support
joint of a foot is the lower of its two points in the original (the paper's
rule).

Defaults: height 4 cm, speed 15 cm/s rather than the 8 cm/s often used for
foot contacts: on the raw real clips 8 cm/s cuts stances into pieces (the Bandai
Namco punch: 17 support phases instead of 11; the CMU walk 02_01 finds a stance
of 0.26 of the cycle per foot instead of 0.32, where a walk has about 0.6).

Ground height (documented choice)
---------------------------------
``ground = min over the support frames of the original height of any point of a
supporting foot`` (the ankle and its descendants, toe-tip End Sites included):
the floor touches the lowest support contact, so the support joints are never
below it and "keep the original height" and "nothing below the ground" can both
hold. Real clips are not at 0 (the CMU dance 05_06
dips to -1 unit; the Bandai Namco helper root sits at 0 while the toe joints
rest at 4 cm), which is why it is estimated and not assumed. With no support
frame at all the lowest height reached by a contact point is used. A float
``ground`` (file units) overrides the estimate.

Helper points (documented choice)
---------------------------------
Points above the first branching joint (a chain of single-child ancestors of
the body, e.g. Bandai Namco's ``joint_Root`` on the floor) that do not move in
the original are helpers: they are translated with the character but never
checked against the ground nor used as anchors.

Corrections
-----------
Lower body exaggerated (a foot point moved, or ``lower_body=True``): per frame
with support, the lift ``dy = min over the feet in support of (original height
- new height)`` of their support joints (the original height raised to a ground
given above it); the paper lifts by the distance of the
support joint to its original height when the new lowest joint is the support
joint. Another foot in support whose support joint would still be too low, and
any point that would end below the ground (the paper's "new lowest joint is not
the support joint"), get their limbs shrunk (below), then the character is
lifted by ``dy``. The paper asks the other joints to be no lower than the
support joint; here they are asked to be no lower than the ground, which is the
lowest support height (a toe-tip End Site rests below the toe joint in real
clips and must not be shrunk for that). Frames without support take ``dy``
interpolated between the neighboring support frames, so the lift has no jumps
in flight or swing phases, and are then shrunk like the others.

Lower body not exaggerated: ``dy = 0``; every point under the ground is put on
it by shrinking its limbs.

When the two aims conflict (an exaggerated support foot above the hips: planting
it would put the body under the floor) the ground wins and the frame is
reported in ``support_missed``; the loop is bounded (64 rounds, then a last pass
with the lift frozen that only shrinks), so "nothing under the ground" always
holds. When a shrink's branch holds the support joint the lift is taken into
account: ``scale = (h0(S) - ground) / (h(S) - h(J_under))`` lands J_under on
the ground after the support joint S is brought back to its original height.

Shrinking (the paper's formula): for the lowest point under its level J_under,
J_above is its first ancestor above that level, and the branch below J_above on
the path to J_under is scaled about J_above by
``scale = h(J_above) / (h(J_above) - h(J_under))`` (heights relative to the
level), which puts J_under exactly on the level and every other point of the
branch above it. Repeated, for all frames at once, until no point is under.
If no ancestor is above the level (the whole chain is under) that frame is
lifted instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.checks import check_positions, check_up_axis

FOOT_SEGMENTS = ("left_foot", "right_foot")


@dataclass(frozen=True, eq=False)
class SupportPhases:
    """Support phases of a clip.

    support : (F, K) bool      foot k in support at frame t
    joint : (F, K) int         the support point (ankle or toe index), -1 when not in support
    contact : (F, K, 2) bool   each of the foot's (ankle, toe) meets the thresholds (after hysteresis)
    rest_heights : (K, 2)      resting height of each contact point, file units
    feet : tuple of (ankle, toe)
    """

    support: np.ndarray
    joint: np.ndarray
    contact: np.ndarray
    rest_heights: np.ndarray
    feet: tuple


@dataclass(frozen=True, eq=False)
class GroundResult:
    """The corrected clip and what was done to it.

    positions : (F, P, 3)       corrected positions, file units
    support : (F, K) bool       support phases of the original
    support_joint : (F, K) int  support point per foot, -1 when not in support
    frames_corrected : int      frames whose positions changed
    corrected : (F,) bool       which frames changed
    lift : (F,) float           vertical translation applied to the whole character, file units
    ground : float              ground height along ``up_axis``, file units
    ground_how : str            how the ground height was found
    lowest_before : float       lowest height above the ground of any checked point before, file units
    lowest_after : float        the same after the correction (>= 0 up to rounding)
    penetrating_before : int    frames with a point more than 1 mm below the ground before
    case : str                  "lower_body" (lift and shrink) or "upper_body" (shrink only)
    feet : tuple                the (ankle, toe) pairs used
    helpers : tuple             helper points left out of the checks
    unit_scale : float          meters per file unit
    support_missed : (F,) bool  support frames where a support joint could not keep its original
                                height without a point going under the ground (the ground wins)
    """

    positions: np.ndarray
    support: np.ndarray
    support_joint: np.ndarray
    frames_corrected: int
    corrected: np.ndarray
    lift: np.ndarray
    ground: float
    ground_how: str
    lowest_before: float
    lowest_after: float
    penetrating_before: int
    case: str
    feet: tuple
    helpers: tuple = ()
    unit_scale: float = 1.0
    phases: SupportPhases | None = field(default=None, repr=False)
    support_missed: np.ndarray | None = None

    def summary(self) -> dict:
        """JSON-ready numbers (meters where a length)."""
        return {
            "case": self.case,
            "frames_corrected": int(self.frames_corrected),
            "penetrating_frames_before": int(self.penetrating_before),
            "ground_m": float(self.ground * self.unit_scale),
            "ground_how": self.ground_how,
            "lowest_before_m": float(self.lowest_before * self.unit_scale),
            "lowest_after_m": float(self.lowest_after * self.unit_scale),
            "support_frames_missed": int(np.count_nonzero(self.support_missed))
            if self.support_missed is not None else 0,
            "max_lift_m": float(np.max(np.abs(self.lift)) * self.unit_scale) if self.lift.size else 0.0,
            "support_fraction": [float(x) for x in self.support.mean(axis=0)] if self.support.size else [],
        }


# ---------------------------------------------------------------- inputs

def foot_points(body_map) -> tuple:
    """(ankle, toe) index pairs from a BodyMap's foot segments (proximal, distal)."""
    feet = []
    for name in FOOT_SEGMENTS:
        segment = body_map.segments.get(name) if hasattr(body_map, "segments") else None
        if segment is None:
            raise ValueError(f"body map has no {name!r} segment; pass the feet as (ankle, toe) pairs")
        feet.append((int(segment.proximal), int(segment.distal)))
    return tuple(feet)


def _resolve_feet(feet, n_points: int) -> tuple:
    if feet is None:
        raise ValueError("feet are required: a BodyMap or a sequence of (ankle, toe) point indices")
    if hasattr(feet, "segments"):
        feet = foot_points(feet)
    pairs = []
    for k, pair in enumerate(feet):
        pair = tuple(int(i) for i in pair)
        if len(pair) != 2:
            raise ValueError(f"feet[{k}] must be an (ankle, toe) pair, got {pair!r}")
        for i in pair:
            if not 0 <= i < n_points:
                raise ValueError(f"feet[{k}] point index {i} out of range for {n_points} points")
        pairs.append(pair)
    if not pairs:
        raise ValueError("at least one foot is needed")
    return tuple(pairs)


def _resolve_parents(parents, n_points: int) -> np.ndarray:
    if parents is None:
        raise ValueError("parents are required: a Skeleton or an array of shape (P,)")
    if hasattr(parents, "parents"):
        parents = parents.parents
    parents = np.asarray(parents, dtype=np.int64)
    if parents.shape != (n_points,):
        raise ValueError(f"parents has shape {parents.shape}, expected ({n_points},) to match positions")
    for i, p in enumerate(parents):
        if p >= i or p < -1:
            raise ValueError(f"parents[{i}] = {p}: parents must come before their children (-1 for a root)")
    return parents


# ---------------------------------------------------------------- tree tables

def _ancestor_table(parents: np.ndarray) -> np.ndarray:
    """(P, D) ancestors of each point, nearest first, padded with -1."""
    n = len(parents)
    chains = []
    for i in range(n):
        chain, p = [], parents[i]
        while p >= 0:
            chain.append(p)
            p = parents[p]
        chains.append(chain)
    depth = max((len(c) for c in chains), default=0)
    table = np.full((n, max(depth, 1)), -1, dtype=np.int64)
    for i, chain in enumerate(chains):
        table[i, :len(chain)] = chain
    return table


def _subtree_table(parents: np.ndarray) -> np.ndarray:
    """(P, P) bool: [a, p] is True when p is a or one of its descendants."""
    n = len(parents)
    table = np.eye(n, dtype=bool)
    for i in range(n):  # parents come first, so a child's row completes after its parent's
        p = parents[i]
        while p >= 0:
            table[p, i] = True
            p = parents[p]
    return table


def helper_points(parents: np.ndarray, original: np.ndarray, tol: float = 1e-9) -> tuple:
    """Static points above the first branching joint (see the module docstring)."""
    helpers = []
    n_children = np.bincount(parents[parents >= 0], minlength=len(parents))
    roots = np.flatnonzero(parents < 0)
    for root in roots:
        i = int(root)
        while n_children[i] == 1:
            span = np.ptp(original[:, i, :], axis=0).max() if len(original) else 0.0
            if span > tol:
                break
            helpers.append(i)
            i = int(np.flatnonzero(parents == i)[0])
    return tuple(helpers)


# ---------------------------------------------------------------- support phases

def _runs(mask: np.ndarray):
    """(F + 1, K) int8: +1 where a True run of a column of the (F, K) mask starts, -1 after it ends."""
    padded = np.zeros((mask.shape[0] + 2,) + mask.shape[1:], dtype=np.int8)
    padded[1:-1] = mask
    edges = np.diff(padded, axis=0)
    return edges


def _remove_short(mask: np.ndarray, min_frames: int, value: bool) -> np.ndarray:
    """Set runs of ``value`` shorter than min_frames to ``not value`` (columns of (F, K))."""
    if min_frames <= 1 or mask.shape[0] == 0:
        return mask
    target = mask if value else ~mask
    out = mask.copy()
    edges = _runs(target)
    for k in range(mask.shape[1]):
        starts = np.flatnonzero(edges[:, k] == 1)
        stops = np.flatnonzero(edges[:, k] == -1)
        # runs touching the clip's ends may be cut by the clip: a stance or a gap there is kept
        short = ((stops - starts) < min_frames) & (starts > 0) & (stops < mask.shape[0])
        if short.any():
            lengths = stops[short] - starts[short]
            index = np.repeat(starts[short], lengths) + (np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths))
            out[index, k] = not value
    return out


def _hysteresis(strict: np.ndarray, loose: np.ndarray) -> np.ndarray:
    """On where ``loose`` holds since a frame where ``strict`` held (vectorized), (F, ...) bool."""
    n = strict.shape[0]
    frame = np.arange(n).reshape((n,) + (1,) * (strict.ndim - 1))
    frame = np.broadcast_to(frame, strict.shape)
    loose = loose | strict
    previous = np.concatenate([np.zeros_like(loose[:1]), loose[:-1]], axis=0)
    run_start = np.maximum.accumulate(np.where(loose & ~previous, frame, -1), axis=0)
    last_strict = np.maximum.accumulate(np.where(strict, frame, -1), axis=0)
    return loose & (last_strict >= run_start) & (last_strict >= 0)


def support_phases(original, feet, unit_scale: float, frame_time: float, *, up_axis: int = 1,
                   height_threshold: float = 0.04, speed_threshold: float = 0.15,
                   hysteresis: float = 1.5, min_duration: float = 0.1) -> SupportPhases:
    """Support phases of each foot from its toe and ankle height and speed.

    Parameters
    ----------
    original : (F, P, 3) positions, file units
    feet : BodyMap or sequence of (ankle, toe) point indices
    unit_scale : meters per file unit
    frame_time : seconds per frame
    height_threshold : meters above the point's resting height
    speed_threshold : meters per second
    hysteresis : factor (>= 1) on both thresholds to stay in contact
    min_duration : seconds; shorter support phases and gaps are removed
    """
    original = check_positions(original, "original")
    up_axis = check_up_axis(up_axis)
    if unit_scale <= 0 or frame_time <= 0:
        raise ValueError(f"unit_scale ({unit_scale}) and frame_time ({frame_time}) must be positive")
    if hysteresis < 1:
        raise ValueError(f"hysteresis must be >= 1, got {hysteresis}")
    feet = _resolve_feet(feet, original.shape[1])
    n_frames = original.shape[0]
    points = np.array(feet, dtype=np.int64)                      # (K, 2)
    track = original[:, points, :] * unit_scale                   # (F, K, 2, 3) meters
    height = track[..., up_axis]                                  # (F, K, 2)
    if n_frames > 1:
        speed = np.linalg.norm(np.gradient(track, frame_time, axis=0), axis=-1)
    else:
        speed = np.zeros_like(height)
    slow = speed < speed_threshold
    enough = slow.sum(axis=0) >= 3
    masked = np.where(slow, height, np.nan)
    with np.errstate(all="ignore"):
        rest_slow = np.nanpercentile(np.where(enough[None], masked, 0.0), 5, axis=0) if n_frames else np.zeros(points.shape)
    rest_all = np.percentile(height, 5, axis=0) if n_frames else np.zeros(points.shape)
    rest = np.where(enough, rest_slow, rest_all)                  # (K, 2) meters
    above = height - rest
    strict = (above < height_threshold) & (speed < speed_threshold)
    loose = (above < height_threshold * hysteresis) & (speed < speed_threshold * hysteresis)
    contact = _hysteresis(strict, loose)                          # (F, K, 2)
    support = contact.any(axis=2)
    min_frames = int(round(min_duration / frame_time))
    support = _remove_short(support, min_frames, value=False)
    support = _remove_short(support, min_frames, value=True)
    lower = np.where(height[..., 0] <= height[..., 1], points[None, :, 0], points[None, :, 1])
    joint = np.where(support, lower, -1)
    return SupportPhases(support=support, joint=joint, contact=contact,
                         rest_heights=rest / unit_scale, feet=feet)


def estimate_ground(original, phases: SupportPhases, parents=None, *, up_axis: int = 1) -> tuple[float, str]:
    """Ground height (file units) from the support phases: see the module docstring.

    With ``parents``, every point of a supporting foot counts (the ankle and its
    descendants: toe joints and toe-tip End Sites), not only the two contact points.
    """
    height = np.asarray(original)[..., up_axis]
    support = phases.support
    if support.any():
        lows = []
        for k, (ankle, toe) in enumerate(phases.feet):
            if parents is not None:
                points = np.flatnonzero(_subtree_table(np.asarray(parents))[ankle])
            else:
                points = np.array([ankle, toe])
            rows = np.flatnonzero(support[:, k])
            if rows.size:
                lows.append(height[np.ix_(rows, points)].min())
        return float(min(lows)), "lowest point of a supporting foot in the original's support phases"
    points = np.array(phases.feet).ravel()
    if height.size == 0:
        return 0.0, "empty clip: 0"
    return float(height[:, points].min()), "no support phase found: lowest contact point of the original"


# ---------------------------------------------------------------- correction

def _scale_branch(positions, heights, frames, under, level, ancestors, subtree, eligible_anchor,
                  keep=None, keep_height=None):
    """Shrink, in each frame of ``frames``, the branch from the first ancestor of
    ``under`` above ``level`` so that ``under`` lands on ``level``.

    positions (F, P, 3) is changed in place; heights (F, P) are the heights the
    test is made on (positions' heights plus the lift). ``keep`` (n,) is the
    support joint whose height the lift will restore to ``keep_height`` (-1 for
    none): when it is inside the branch the lift changes with the shrink, and
    ``scale = (keep_height - level) / (h(keep) - h(under))`` puts ``under`` on the
    level after that lift. Returns the frames and points where no ancestor was
    above the level (to be lifted instead).
    """
    chain = ancestors[under]                                              # (n, D)
    valid = chain >= 0
    chain_h = np.where(valid, heights[frames[:, None], np.maximum(chain, 0)], -np.inf)
    ok = valid & (chain_h > level[:, None]) & eligible_anchor[np.maximum(chain, 0)]
    has = ok.any(axis=1)
    first = np.argmax(ok, axis=1)
    rows = np.flatnonzero(has)
    if rows.size:
        f = frames[rows]
        anchor = chain[rows, first[rows]]
        # the child of the anchor on the path to `under`
        child = np.where(first[rows] > 0, chain[rows, np.maximum(first[rows] - 1, 0)], under[rows])
        h_a = heights[f, anchor]
        h_u = heights[f, under[rows]]
        scale = (h_a - level[rows]) / (h_a - h_u)                         # the paper's formula
        if keep is not None:
            k = keep[rows]
            inside = (k >= 0) & subtree[child, np.maximum(k, 0)]
            if inside.any():
                h_k = heights[f[inside], k[inside]]
                # keep under the level (a ground given above a support joint) and the
                # lowest point: the quotient is -inf, clipped to 0 (the ground wins)
                with np.errstate(divide="ignore"):
                    scale[inside] = np.clip((keep_height[rows][inside] - level[rows][inside])
                                            / (h_k - h_u[inside]), 0.0, 1.0)
        origin = positions[f, anchor, :][:, None, :]                      # (n, 1, 3)
        mask = subtree[child][:, :, None]                                 # (n, P, 1)
        block = positions[f]
        positions[f] = np.where(mask, origin + scale[:, None, None] * (block - origin), block)
    return frames[~has], under[~has]


def _lowest_under(heights, eligible, ground, tol):
    """Frames with a checked point under the ground, and that lowest point."""
    masked = np.where(eligible[None, :], heights, np.inf)
    under = np.argmin(masked, axis=1)
    low = masked[np.arange(heights.shape[0]), under]
    frames = np.flatnonzero(low < ground - tol)
    return frames, under[frames]


class _Corrector:
    """The correction loop on arrays: see "Corrections" in the module docstring."""

    def __init__(self, positions, original, joint, ground, eligible, parents, up_axis, tol):
        self.out = positions.copy()
        self.original = original
        self.joint = joint                      # (F, K) support joints, -1 outside support; None: no lift
        self.ground = ground
        self.eligible = eligible
        self.ancestors = _ancestor_table(parents)
        self.subtree = _subtree_table(parents)
        self.up = up_axis
        self.tol = tol
        n_frames = positions.shape[0]
        self.extra = np.zeros(n_frames)         # lifts for frames where no limb could be shrunk
        self.lift = np.zeros(n_frames)
        self.rise = np.zeros(n_frames)          # this round's lifts to second feet that could not be shrunk
        self.primary = np.full(n_frames, -1)
        self.primary_height = np.zeros(n_frames)

    def _update_lift(self) -> bool:
        """Lift from the support joints; shrink the other support feet. Returns True if any shrunk."""
        n_frames = self.out.shape[0]
        self.lift = self.extra.copy()
        self.rise = np.zeros(n_frames)
        if self.joint is None:
            return False
        joint = self.joint
        in_support = joint >= 0
        frames_s = np.flatnonzero(in_support.any(axis=1))
        if frames_s.size == 0:
            return False
        safe = np.maximum(joint, 0)
        t = np.arange(n_frames)[:, None]
        # A support joint is brought back to its original height, or onto a ground given
        # above it (the ground wins). Aimed under the ground, the primary foot's lift put
        # the other foot under it, that foot was shrunk onto the ground and became the
        # primary the next round, 5 mm lower than the first: round after round the
        # body sank and the legs shrank, to nothing in 64 rounds.
        target = np.maximum(self.original[t, safe, self.up], self.ground)
        need = np.where(in_support, target - self.out[t, safe, self.up], np.inf)
        best = need.argmin(axis=1)
        dy_s = need[frames_s, best[frames_s]]
        base = np.interp(np.arange(n_frames), frames_s, dy_s)
        base[frames_s] = dy_s
        base[np.abs(base) <= self.tol] = 0.0
        self.lift = base + self.extra
        self.primary[:] = -1
        self.primary[frames_s] = joint[frames_s, best[frames_s]]
        self.primary_height[frames_s] = target[frames_s, best[frames_s]]
        shrunk = False
        for k in range(joint.shape[1]):
            rows = frames_s[(need[frames_s, k] > dy_s + self.tol) & np.isfinite(need[frames_s, k])]
            if rows.size == 0:
                continue
            heights = self.out[..., self.up] + self.lift[:, None]
            # Foot k's level in the lifted frame: its original height, raised like the primary
            # foot's by ``extra`` (the lift of frames where no limb could be shrunk). With the
            # original height alone, a frame raised by ``extra`` could have foot k above its
            # level: a "shrink" that stretched, or divided by zero on a collapsed branch.
            level = target[rows, k] + self.extra[rows]
            stuck, points = _scale_branch(self.out, heights, rows, joint[rows, k], level, self.ancestors,
                                          self.subtree, self.eligible)
            shrunk = shrunk or stuck.size < rows.size
            if stuck.size:  # no ancestor above: lift to that foot instead, seen by the next shrink too
                # Worked out again each round from the lift without it: kept in ``extra``, the
                # same rise came back the next round on top of itself and the frame rose
                # without bound (by the rise once per round).
                rise = target[stuck, k] + self.extra[stuck] - heights[stuck, points]
                self.rise[stuck] += rise
                self.lift[stuck] += rise
        return shrunk

    def _shrink_under(self, keep_support: bool) -> bool:
        heights = self.out[..., self.up] + self.lift[:, None]
        frames, under = _lowest_under(heights, self.eligible, self.ground, self.tol)
        if frames.size == 0:
            return False
        level = np.full(frames.size, self.ground)
        # In a frame lifted to a second foot that could not be shrunk (``rise``), that foot
        # sets the lift, which a shrink of the primary foot's branch does not change: the
        # paper's scale then lands the point on the ground.
        keep = np.where(self.rise[frames] > 0, -1, self.primary[frames]) if keep_support else None
        keep_height = self.primary_height[frames] + self.extra[frames] if keep_support else None
        stuck, points = _scale_branch(self.out, heights, frames, under, level, self.ancestors, self.subtree,
                                      self.eligible, keep, keep_height)
        if stuck.size:
            self.extra[stuck] += self.ground - heights[stuck, points]
            self.lift[stuck] += self.ground - heights[stuck, points]
        return True

    def run(self, max_rounds: int = 64) -> None:
        for _ in range(max_rounds):
            shrunk = self._update_lift()
            if not self._shrink_under(keep_support=True) and not shrunk:
                break
        # with the lift frozen, make sure nothing is left under the ground
        for _ in range(4 * self.out.shape[1] + 4):
            if not self._shrink_under(keep_support=False):
                break
        self.out[..., self.up] += self.lift[:, None]


def apply_ground_constraint(positions, original=None, feet=None, parents=None, unit_scale: float = 1.0,
                            up_axis: int = 1, *, frame_time: float, lower_body: bool | None = None,
                            ground: float | None = None, height_threshold: float = 0.04,
                            speed_threshold: float = 0.15, hysteresis: float = 1.5,
                            min_duration: float = 0.1, moved_tolerance: float = 1e-4) -> GroundResult:
    """Keep the feet in support where they were and every point above the ground.

    Parameters
    ----------
    positions : (F, P, 3)
        The exaggerated positions, file units.
    original : (F, P, 3) or None
        The clip before exaggeration (support phases and the ground are taken
        from it); None means ``positions`` is the original.
    feet : BodyMap or sequence of (ankle, toe) point indices
        With a BodyMap, its ``left_foot`` and ``right_foot`` segments (proximal = ankle, distal = toe).
    parents : Skeleton or (P,) int array
    unit_scale : float
        Meters per file unit (thresholds are in meters).
    up_axis : int
        0, 1 or 2.
    frame_time : float
        Seconds per frame (speeds are in meters per second).
    lower_body : bool or None
        Whether the lower body was exaggerated (the paper's first case). None:
        True when a foot point moved by more than ``moved_tolerance`` meters.
    ground : float or None
        Ground height in file units; None estimates it (module docstring).
    height_threshold, speed_threshold, hysteresis, min_duration
        Support detection, see :func:`support_phases`.

    Returns
    -------
    GroundResult
    """
    positions = check_positions(positions)
    original = positions if original is None else check_positions(original, "original", shape=positions.shape)
    up_axis = check_up_axis(up_axis)
    n_frames, n_points = positions.shape[:2]
    feet = _resolve_feet(feet, n_points)
    parents = _resolve_parents(parents, n_points)
    phases = support_phases(original, feet, unit_scale, frame_time, up_axis=up_axis,
                            height_threshold=height_threshold, speed_threshold=speed_threshold,
                            hysteresis=hysteresis, min_duration=min_duration)
    if ground is None:
        ground, how = estimate_ground(original, phases, parents, up_axis=up_axis)
    else:
        ground, how = float(ground), "given"
    helpers = helper_points(parents, original)
    checked = np.setdiff1d(np.arange(n_points), np.array(helpers, dtype=np.int64))
    foot_index = np.array(feet).ravel()
    if lower_body is None:
        moved = np.abs(positions[:, foot_index] - original[:, foot_index]).max() if n_frames else 0.0
        lower_body = bool(moved * unit_scale > moved_tolerance)
    tol = 1e-9 * max(1.0, float(np.ptp(original[..., up_axis])) if n_frames else 1.0)

    heights_before = positions[:, checked, up_axis] - ground
    lowest_before = float(heights_before.min()) if heights_before.size else 0.0
    penetrating = int(np.count_nonzero((heights_before < -0.001 / unit_scale).any(axis=1)))

    eligible = np.zeros(n_points, dtype=bool)
    eligible[checked] = True
    corrector = _Corrector(positions, original, phases.joint if lower_body else None, ground, eligible,
                           parents, up_axis, tol)
    corrector.run()
    out, lift = corrector.out, corrector.lift
    missed = np.zeros(n_frames, dtype=bool)
    if lower_body and n_frames:
        frames, feet_s = np.nonzero(phases.joint >= 0)
        joints = phases.joint[frames, feet_s]
        off = np.abs(out[frames, joints, up_axis] - original[frames, joints, up_axis]) > 1e-6 / unit_scale
        missed[frames[off]] = True

    heights_after = out[:, checked, up_axis] - ground
    lowest_after = float(heights_after.min()) if heights_after.size else 0.0
    corrected = np.abs(out - positions).max(axis=(1, 2)) > 1e-12 * max(1.0, np.abs(positions).max()) \
        if n_frames else np.zeros(0, dtype=bool)
    return GroundResult(positions=out, support=phases.support, support_joint=phases.joint,
                        frames_corrected=int(np.count_nonzero(corrected)), corrected=corrected,
                        lift=lift, ground=ground, ground_how=how, lowest_before=lowest_before,
                        lowest_after=lowest_after, penetrating_before=penetrating,
                        case="lower_body" if lower_body else "upper_body", feet=feet,
                        helpers=helpers, unit_scale=float(unit_scale), phases=phases,
                        support_missed=missed)
