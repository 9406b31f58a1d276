"""The body map: joints -> the paper's 16 body parts and the limb groups a gesture can select.

A ``Segment`` runs from a proximal to a distal point (indices into the
positions array of shape (F, J, 3) from forward kinematics). A ``LimbGroup``
lists its points from its root joint outwards in hierarchical order, and its
segments from the root limb outwards (the order of the mesh scale
MS_i = magnitude + i * F of the paper's equation 8).
"""

from __future__ import annotations

from dataclasses import dataclass

SEGMENT_NAMES = (
    "pelvis", "abdomen", "chest", "head",
    "left_upper_arm", "left_forearm", "left_hand",
    "right_upper_arm", "right_forearm", "right_hand",
    "left_thigh", "left_shin", "left_foot",
    "right_thigh", "right_shin", "right_foot",
)

GROUP_NAMES = (
    "left_arm", "right_arm", "left_leg", "right_leg",
    "both_legs", "upper_body", "head", "full_body",
)


@dataclass(frozen=True)
class Segment:
    """One of the 16 body parts: a limb mesh spans proximal -> distal."""

    name: str
    proximal: int
    distal: int


@dataclass(frozen=True)
class LimbGroup:
    """What a gesture selects.

    root : int       the joint the group's motion is taken relative to
    centre : int     the centre-of-view joint for the camera (elbow for an arm)
    points : tuple   the group's points, root first, parents before children
    segments : tuple segment names, the root limb first
    chains : tuple   tuple of point-index tuples, each a chain root -> end
    """

    name: str
    root: int
    centre: int
    points: tuple
    segments: tuple
    chains: tuple


@dataclass(frozen=True)
class BodyMap:
    """segments: name -> Segment (all 16); groups: name -> LimbGroup (all 8);
    how: "names:<rig>" or "topology", saying how the map was found."""

    segments: dict
    groups: dict
    how: str = ""
