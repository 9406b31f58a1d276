"""Skeletons and motions as arrays.

Glossary (shapes)
-----------------
J   number of points: the joints, followed in file order by their End Sites,
    which are kept as leaf points with no channels (``is_end_site``)
C   number of channels in a frame (all joints' channels, in file order)
F   number of frames

Skeleton.parents   (J,) int64, -1 for the root
Skeleton.offsets   (J, 3) float64, the OFFSET of each point in its parent's frame
Motion.values      (F, C) float64, the channel values as read (degrees, file units)

Forward kinematics (``workbench.motion.kinematics``) turns a Motion into global
positions of shape (F, J, 3) in file units; ``Motion.unit_scale`` says how many
meters one file unit is.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy.

    Attributes
    ----------
    names : tuple of str, length J
        Joint names; an End Site is named after its parent plus ``"_end"``.
    parents : array, shape (J,)
        Index of each point's parent, -1 for the root. Parents come first.
    offsets : array, shape (J, 3)
        Rest offsets from the parent, in file units.
    channels : tuple of tuple of str, length J
        Each joint's channels in file order (empty for End Sites).
    is_end_site : array of bool, shape (J,)
    """

    names: tuple
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple
    is_end_site: np.ndarray

    @property
    def n_points(self) -> int:
        return len(self.names)

    @property
    def joint_indices(self) -> np.ndarray:
        """Indices of the real joints (End Sites left out)."""
        return np.flatnonzero(~np.asarray(self.is_end_site))

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint named {name!r} in this skeleton") from None

    def children(self, index: int) -> np.ndarray:
        return np.flatnonzero(np.asarray(self.parents) == index)


@dataclass(frozen=True, eq=False)
class Motion:
    """A skeleton and its channel values over time.

    Attributes
    ----------
    skeleton : Skeleton
    values : array, shape (F, C)
    frame_time : float
        Seconds per frame.
    unit_scale : float
        Meters per file unit (detected from the skeleton's height when loading).
    source : str
        Where it came from (a path, or ``"synthetic:<name>"``).
    """

    skeleton: Skeleton
    values: np.ndarray
    frame_time: float
    unit_scale: float = 1.0
    source: str = ""
    metadata: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(np.asarray(self.values).shape[0])

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        return self.n_frames * self.frame_time
