"""Pull primitive with a floating gripper in a ``CabinetWorld``, and Where2Act's success label.

Task sheet (one interaction):
- state: the object at some joint values on its table (PhysX state restored before every pull);
- action: a pixel of a head-camera view and a primitive, PullH (pull direction: the outward surface normal
  projected on the horizontal plane) or PullV (pull direction: straight down, world -z);
- execution: the gripper pose comes from the surface normal at the pixel (approach along -normal from
  ``approach`` m away; contact is the pixel's surface point); "closing" attaches the floating gripper to
  the touched link at that point as a force-limited Cartesian spring (docs/platform.md: a spring anchored in
  the link frame pulls drawers/doors along their true joint, ~k 2000 N/m); the gripper's target then moves
  ``distance`` m along the pull direction over ``duration`` s and is held for ``settle`` s;
- label (Where2Act): success iff the contact is on a movable link, that link's joint changed by more than
  ``min_joint_change`` (m or rad) or by more than ``min_range_fraction`` of its range, and the touched point
  moved along the pull direction (cosine > ``min_cosine``).
The floating gripper is the spring itself (no finger geometry), so grasp failures from finger collisions
are not modelled; a pull whose contact is not on a movable link is a failure without simulating it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.world.gripper import DragConfig, drag_link
from perception.world.scene import CabinetWorld

PRIMITIVES = ("PullH", "PullV")


@dataclass(frozen=True)
class PullConfig:
    """The pull primitive and the success rule."""

    distance: float = 0.12
    """How far the gripper target moves, metres (Where2Act: 0.1-0.15)."""
    approach: float = 0.05
    """Pre-contact offset along the surface normal, metres (the gripper's start pose)."""
    duration: float = 1.0
    """Seconds over which the target moves."""
    settle: float = 0.25
    """Seconds the target is held at the end."""
    stiffness: float = 2000.0
    """Spring stiffness, N/m."""
    damping: float = 40.0
    """Spring damping, N s/m."""
    max_force: float = 40.0
    """Force limit of the gripper, N (below the base's sliding friction, docs/platform.md)."""
    min_joint_change: float = 0.01
    """Joint change that counts as moved, m or rad."""
    min_range_fraction: float = 0.5
    """...or this fraction of the joint's range."""
    min_cosine: float = 0.5
    """Cosine between the touched point's motion and the pull direction."""


@dataclass
class PullResult:
    success: bool
    movable: bool
    joint_change: float
    """|change| of the touched link's joint, m or rad (0 on a fixed link)."""
    cosine: float
    """Cosine between the touched point's displacement and the pull direction (0 if it did not move)."""
    base_displacement: float


def pull_direction(primitive: str, normal: np.ndarray) -> np.ndarray:
    """(3,) unit world direction of ``primitive`` at a surface with outward unit ``normal`` (world)."""
    if primitive == "PullV":
        return np.array([0.0, 0.0, -1.0])
    if primitive != "PullH":
        raise ValueError(f"primitive {primitive!r}: expected one of {PRIMITIVES}")
    h = np.array([normal[0], normal[1], 0.0])
    n = np.linalg.norm(h)
    return h / n if n > 1e-6 else np.array([-1.0, 0.0, 0.0])  # a horizontal face: pull towards the front


def surface_normals(points: np.ndarray, valid: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit normals from a (H, W, 3) world point image (finite differences), facing ``eye``."""
    dx = np.zeros_like(points)
    dy = np.zeros_like(points)
    dx[:, 1:-1] = points[:, 2:] - points[:, :-2]
    dy[1:-1] = points[2:] - points[:-2]
    n = np.cross(dx, dy)
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.where(norm > 1e-9, n / np.maximum(norm, 1e-12), 0.0)
    flip = ((eye - points) * n).sum(-1, keepdims=True) < 0
    n = np.where(flip, -n, n)
    n[~valid] = 0.0
    return n


def joint_of_link(world: CabinetWorld, link_name: str) -> int | None:
    """Index into ``world.joint_names`` of the movable joint whose child is ``link_name``, else None."""
    for j, joint in enumerate(world.desc.movable_joints):
        if joint.child == link_name:
            return j
    return None


def execute_pull(world: CabinetWorld, link_name: str, point: np.ndarray, direction: np.ndarray,
                 config: PullConfig = PullConfig()) -> PullResult:
    """Pull ``link_name`` at world ``point`` (3,) along unit ``direction`` (3,) and label the outcome.

    The PhysX state is restored afterwards, so repeated pulls start from the same state."""
    j = joint_of_link(world, link_name)
    if j is None:  # contact on a fixed body: Where2Act's first condition fails, nothing to simulate
        return PullResult(False, False, 0.0, 0.0, 0.0)
    physx = world.scene.physx_system
    saved = physx.pack()
    q0 = world.get_joint_positions()[j]
    base0 = world.base_pose()[:3, 3].copy()
    drag = DragConfig(config.stiffness, config.damping, config.max_force, speed=config.distance / config.duration,
                      settle=config.settle)
    anchor = drag_link(world, link_name, point, point + direction * config.distance, drag)
    change = abs(float(world.get_joint_positions()[j] - q0))
    moved = anchor - point
    dist = np.linalg.norm(moved)
    cosine = float(moved @ direction / dist) if dist > 1e-6 else 0.0
    base = float(np.linalg.norm(world.base_pose()[:3, 3] - base0))
    physx.unpack(saved)
    joint = world.desc.movable_joints[j]
    enough = change > config.min_joint_change or change > config.min_range_fraction * (joint.upper - joint.lower)
    return PullResult(bool(enough and cosine > config.min_cosine), True, change, cosine, base)
