"""One typed description of an articulated object, read from any PartNet-Mobility folder.

It is the single source for building the SAPIEN articulation (``perception.world.articulation``) and for
analytic forward kinematics (``perception.assets.kinematics``). Frames follow URDF: every link has a
frame; a joint's ``origin`` is the child link's frame in the parent link's frame at joint value 0; the
joint axis is expressed in that joint (= child link) frame. Units: metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

JOINT_TYPES = ("fixed", "revolute", "continuous", "prismatic")
MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
CONTINUOUS_RANGE = (0.0, 6.283185307179586)
"""Limits (radians) a continuous joint gets: one full turn, after which its value repeats."""
NON_TARGET_SEMANTICS = ("button", "knob", "shelf", "rotation_tray")
"""``semantics.txt`` labels of movable parts no task targets (dishwasher buttons and racks, oven knobs, a
microwave's turntable): they move, but nothing is put behind them."""


class AssetError(ValueError):
    """Malformed asset: the message names the file, the element and the offending value."""


@dataclass(frozen=True)
class Geometry:
    """A visual or collision geometry.

    ``kind`` is ``mesh`` (``mesh`` is an absolute path, ``scale`` (3,)), or a URDF primitive ``box``
    (``size`` (3,) full extents, metres), ``cylinder`` (``size`` = (radius, length, 0); axis z) or
    ``sphere`` (``size`` = (radius, 0, 0)).
    """

    kind: str
    mesh: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Visual:
    """A named shape attached to a link; ``origin`` (4, 4) is the shape's pose in the link frame."""

    name: str
    geometry: Geometry
    origin: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Link:
    """A rigid link. ``semantic`` / ``joint_label`` come from ``semantics.txt`` (e.g. ``drawer`` / ``slider``)."""

    name: str
    visuals: tuple[Visual, ...]
    collisions: tuple[Visual, ...]
    semantic: str | None = None
    joint_label: str | None = None


@dataclass(frozen=True)
class Joint:
    """A URDF joint.

    ``origin`` (4, 4): child frame in parent frame at q = 0. ``axis`` (3,): unit vector in the child
    (joint) frame, exactly as the URDF gives it (flipped door axes stay flipped; limits stay as written).
    ``lower``/``upper``: radians (revolute) or metres (prismatic); 0 and 2 pi (one turn, ``CONTINUOUS_RANGE``)
    for continuous (knobs), so every stage can draw and set them; 0 for fixed.
    """

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray = field(repr=False)
    axis: np.ndarray = field(repr=False)
    lower: float = 0.0
    upper: float = 0.0

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES


@dataclass(frozen=True)
class Placement:
    """How the object stands in the world: ``strug.json`` of a real-size copy (``real_size``); the default
    (a generated cabinet's folder, or an original real folder) is on the table at the scene's density."""

    on_floor: bool = False
    mass: float | None = None
    """Total mass, kg (the links' masses scaled to it); None: the scene's density decides."""
    scale: float = 1.0
    """Metres per unit of the source folder (1 for generated objects)."""
    source: Path | None = None
    """The original folder of a real-size copy."""


@dataclass(frozen=True)
class ObjectDescription:
    """An articulated object: links in a tree rooted at ``root`` (topological order, root first)."""

    folder: Path
    name: str
    category: str | None
    root: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    placement: Placement = field(default_factory=Placement)

    def link(self, name: str) -> Link:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(f"{self.folder}: no link named {name!r}")

    def joint(self, name: str) -> Joint:
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise KeyError(f"{self.folder}: no joint named {name!r}")

    @property
    def movable_joints(self) -> tuple[Joint, ...]:
        """Movable joints in the description's (topological) order: the order of every qpos vector here."""
        return tuple(j for j in self.joints if j.movable)

    def target_joints(self, kind: str) -> tuple[Joint, ...]:
        """Movable joints of ``kind`` (prismatic or revolute) a task may target: not continuous (knobs),
        their link not labelled one of ``NON_TARGET_SEMANTICS``."""
        return tuple(j for j in self.movable_joints if j.type == kind
                     and self.link(j.child).semantic not in NON_TARGET_SEMANTICS)

    def parent_joint(self, link_name: str) -> Joint | None:
        for joint in self.joints:
            if joint.child == link_name:
                return joint
        return None

    def limits(self) -> np.ndarray:
        """(J, 2) float64 lower/upper of the movable joints (radians or metres)."""
        return np.array([[j.lower, j.upper] for j in self.movable_joints], dtype=np.float64).reshape(-1, 2)
