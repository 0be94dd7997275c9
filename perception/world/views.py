"""Where a head camera looks from, given a ``CabinetWorld``: object bounds, front direction, view sampling."""
from __future__ import annotations

import numpy as np
import sapien

from perception.world.camera import CameraConfig, sample_camera_pose, sample_camera_poses
from perception.world.scene import CabinetWorld, articulation_aabb


def object_bounds(world: CabinetWorld) -> np.ndarray:
    """(2, 3) world AABB of the object at its current joint values, metres."""
    return articulation_aabb(world.articulation)


def front_direction(world: CabinetWorld) -> np.ndarray:
    """(3,) unit world direction the object's front faces: the base's -x (PartNet's +z front)."""
    return -world.base_pose()[:3, 0]


def sample_view(world: CabinetWorld, config: CameraConfig, rng: np.random.Generator,
                bounds: np.ndarray | None = None) -> sapien.Pose:
    """A head-camera pose around the object (closed-state ``bounds`` keep views comparable across joints)."""
    lo, hi = object_bounds(world) if bounds is None else bounds
    return sample_camera_pose(config, (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2), front_direction(world), rng)


def sample_views(config: CameraConfig, rng: np.random.Generator, bounds: np.ndarray, front: np.ndarray,
                 count: int) -> list[sapien.Pose]:
    """``count`` calls of ``sample_view`` at once (the same draws and poses): ``bounds`` (2, 3) metres and
    ``front`` (3,) as ``front_direction(world)`` gives them."""
    lo, hi = bounds
    return sample_camera_poses(config, (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2), front, rng, count)
