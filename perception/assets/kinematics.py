"""Analytic forward kinematics of an ``ObjectDescription`` (numpy only, no simulator).

All poses are (4, 4) float64 homogeneous transforms; ``world_T_link`` maps link-frame points to world.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from perception.assets.description import Joint, ObjectDescription


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """(3, 3) rotation of URDF roll-pitch-yaw (radians): R = Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` radians about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def make_transform(xyz: Sequence[float] = (0, 0, 0), rotation: np.ndarray | None = None) -> np.ndarray:
    """(4, 4) transform from a translation (metres) and an optional (3, 3) rotation."""
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    out[:3, 3] = xyz
    return out


def joint_motion(joint: Joint, q: float) -> np.ndarray:
    """(4, 4) motion of the child frame relative to the joint frame at value ``q`` (rad or m)."""
    if joint.type in ("revolute", "continuous"):
        return make_transform(rotation=axis_angle_matrix(joint.axis, q))
    if joint.type == "prismatic":
        return make_transform(joint.axis * q)
    return np.eye(4)


def _as_mapping(desc: ObjectDescription, qpos: Mapping[str, float] | Sequence[float] | np.ndarray | None):
    if qpos is None:
        return {}
    if isinstance(qpos, Mapping):
        return dict(qpos)
    values = np.asarray(qpos, dtype=np.float64).reshape(-1)
    names = [j.name for j in desc.movable_joints]
    if len(values) != len(names):
        raise ValueError(f"{desc.name}: qpos has {len(values)} values, expected {len(names)} ({names})")
    return dict(zip(names, values))


def link_poses(
    desc: ObjectDescription,
    qpos: Mapping[str, float] | Sequence[float] | np.ndarray | None = None,
    base_pose: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """World pose (4, 4) of every link.

    qpos: joint values by joint name, or (J,) in ``desc.movable_joints`` order; missing joints are 0.
    base_pose: (4, 4) world pose of the root link (identity when None).
    """
    values = _as_mapping(desc, qpos)
    poses = {desc.root: np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=np.float64)}
    for joint in desc.joints:  # topological order: the parent is always done first
        poses[joint.child] = poses[joint.parent] @ joint.origin @ joint_motion(joint, values.get(joint.name, 0.0))
    return poses


def joint_axes(
    desc: ObjectDescription,
    qpos: Mapping[str, float] | Sequence[float] | np.ndarray | None = None,
    base_pose: np.ndarray | None = None,
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """For each movable joint: (origin (3,), unit direction (3,)) of its axis in the world frame, metres."""
    poses = link_poses(desc, qpos, base_pose)
    out = {}
    for joint in desc.movable_joints:
        frame = poses[joint.parent] @ joint.origin  # rotating about the axis does not move the axis
        out[joint.name] = (frame[:3, 3].copy(), frame[:3, :3] @ joint.axis)
    return out


def transform_points(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) transform to (N, 3) points."""
    return points @ transform[:3, :3].T + transform[:3, 3]
